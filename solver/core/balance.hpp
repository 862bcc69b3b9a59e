#pragma once
// How a team's threads share a pass over a range, so that they finish together. Thread t of nt
// takes the items [start(t), start(t + 1)) of n; after each pass the cuts move toward even
// times, each thread's share going as the rate (items per second) it showed in that pass. The
// split chooses only who does which item: a pass that uses it must give the same bits under
// any split (the pair passes do: every pair writes its own slot, and the gather sums in the
// list's order).
//
// A static split by item count leaves one thread waiting wherever the cost per item differs
// along the range: the pairs of a forming bed's lowest rows touch and those of its top are
// apart (in the paper's fill one thread's share took up to twice the other's), and in a dense
// bed one half of the rows has a few per cent more contacts.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace dem {

class TimedSplit {
 public:
  /// Where thread t of nt starts in [0, n) (n for t = nt). Even shares until a pass was timed.
  std::size_t start(std::size_t t, std::size_t nt, std::size_t n) const {
    if (t == 0) return 0;
    if (t >= nt) return n;
    const double c = cut_.size() == nt + 1 ? cut_[t] : double(t) / double(nt);
    return std::min(n, std::size_t(c * double(n)));
  }

  /// Inside the team: thread t took `seconds` for its `items` (each thread its own slot).
  void record(std::size_t t, double seconds, std::size_t items) {
    if (t < timed_.size()) timed_[t] = {seconds, double(items)};
  }

  /// Before the team: nt threads will record.
  void begin(std::size_t nt) {
    if (timed_.size() != nt) timed_.assign(nt, {});
    for (auto& s : timed_) s = {};
  }

  /// After the team: move the cuts halfway toward shares in proportion to the measured rates.
  /// A pass with a thread that took no measurable time leaves them where they are; one with a
  /// thread that had no items puts them back to even shares.
  /// No share falls below a tenth of an even one (a thread that was preempted once recovers).
  void update() {
    const std::size_t nt = timed_.size();
    if (nt < 2 || fixed_) return;
    if (cut_.size() != nt + 1) {
      cut_.resize(nt + 1);
      for (std::size_t t = 0; t <= nt; ++t) cut_[t] = double(t) / double(nt);
    }
    rate_.resize(nt);
    share_.resize(nt);
    std::vector<double>& rate = rate_;
    std::vector<double>& share = share_;
    double total = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      if (!(timed_[t].items > 0)) {  // a range too short to share: even shares again
        cut_.clear();
        return;
      }
      if (!(timed_[t].seconds > 0)) return;
      rate[t] = timed_[t].items / timed_[t].seconds;
      total += rate[t];
    }
    const double floor = 0.1 / double(nt);
    double sum = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      const double now = cut_[t + 1] - cut_[t];
      share[t] = std::max(floor, now + 0.5 * (rate[t] / total - now));
      sum += share[t];
    }
    for (std::size_t t = 0; t < nt; ++t) cut_[t + 1] = cut_[t] + share[t] / sum;
    cut_[nt] = 1;
  }

  /// Fixed cuts (fractions of the range, 0 < c_1 < ... < 1, one per thread boundary) that no
  /// pass moves: tests run a pass under an uneven split.
  void fix(const std::vector<double>& cuts) {
    cut_.assign(1, 0.0);
    cut_.insert(cut_.end(), cuts.begin(), cuts.end());
    cut_.push_back(1.0);
    fixed_ = true;
  }

 private:
  struct Timed {
    double seconds = 0, items = 0;
    char pad[48];  // one cache line a thread
  };
  std::vector<double> cut_;  // nt + 1 fractions of the range, cut_[0] = 0, cut_[nt] = 1
  std::vector<Timed> timed_;
  std::vector<double> rate_, share_;  // update()'s, kept to spare an allocation a pass
  bool fixed_ = false;
};

}  // namespace dem
