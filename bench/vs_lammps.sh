#!/usr/bin/env bash
# The dense benchmark side by side with LAMMPS, in one invocation: LAMMPS (Debian `lammps`,
# GRANULAR: ../shared/bench/lammps/run.sh) and build/bench_dense's full Hertz-Mindlin row (the
# Mindlin form of the paper), the same row with the incremental Mindlin form (LAMMPS's `tangential
# mindlin`: the stored force, dF = -8 G* a v_t dt, capped at mu F_n) and its paper-physics row
# (Thornton-Ning + Mindlin + rolling + bridges, on the same packing) run alternately, ROUNDS times at 1 and at 2 workers; prints every run, the best of each, and the
# ratios ours / LAMMPS's Hertz-Mindlin at each worker count, with the CPU and the SIMD target
# named (DEM_SIMD forces another target).
# Usage: bench/vs_lammps.sh [ROUNDS] [STEPS]   (default 2 rounds, 15000 timed steps)
# Needs: cmake --build build --target bench_dense; apt-get install lammps openmpi-bin.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
rounds=${1:-2}; steps=${2:-15000}
lammps=${LAMMPS_RUN:-../shared/bench/lammps/run.sh}
[[ -x build/bench_dense ]] || { echo "build/bench_dense not built: cmake --build build --target bench_dense" >&2; exit 1; }
[[ -f "$lammps" ]] || { echo "LAMMPS runner $lammps not found (LAMMPS_RUN)" >&2; exit 1; }

cpu=$(lscpu | awk -F: '/Model name/ {gsub(/^ +/, "", $2); print $2; exit}')
flags=$(grep -o -w -E 'avx512f|avx2|fma|sse4_2' /proc/cpuinfo | sort -u | tr '\n' ' ')
target=$(build/dem --version 2>/dev/null | awk '/SIMD target/ {print $3}')
echo "cpu: $cpu ($(nproc) cores; flags: $flags); our SIMD target: ${target:-?}"

declare -A best_ours best_lmp best_paper best_inc
for w in 1 2; do best_ours[$w]=0; best_lmp[$w]=0; best_paper[$w]=0; best_inc[$w]=0; done
max() { awk -v a="$1" -v b="$2" 'BEGIN {print (a > b) ? a : b}'; }
for ((r = 1; r <= rounds; ++r)); do
  for w in 1 2; do
    l=$(bash "$lammps" "$w" "$steps" | sed -n 's/.*particle_steps_per_s=\([0-9.e+]*\).*/\1/p')
    o=$(build/bench_dense --full-only --threads "$w" --repeat 1 --steps "$steps" |
        awk -v w="$w" '$1 == "full" && $6 == w {print $7}')
    inc=$(build/bench_dense --full-only --tangential mindlin_incremental --threads "$w" --repeat 1 --steps "$steps" |
        awk -v w="$w" '$1 == "full" && $6 == w {print $7}')
    pp=$(build/bench_dense --paper-only --threads "$w" --repeat 1 --steps "$steps" |
        awk -v w="$w" '$1 == "paper" && $4 == w {print $5}')
    [[ -n "$l" && -n "$o" && -n "$inc" && -n "$pp" ]] ||
      { echo "a run printed no rate (lammps '$l', ours '$o', incremental '$inc', paper '$pp')" >&2; exit 1; }
    echo "round $r workers $w: lammps $l  ours $o  ours, incremental Mindlin $inc  ours, paper physics $pp particle-steps/s"
    best_lmp[$w]=$(max "${best_lmp[$w]}" "$l")
    best_ours[$w]=$(max "${best_ours[$w]}" "$o")
    best_paper[$w]=$(max "${best_paper[$w]}" "$pp")
    best_inc[$w]=$(max "${best_inc[$w]}" "$inc")
  done
done
for w in 1 2; do
  awk -v w="$w" -v o="${best_ours[$w]}" -v l="${best_lmp[$w]}" \
    'BEGIN {printf "best, %d worker(s): ours %.3g, LAMMPS %.3g particle-steps/s: ratio %.2f\n", w, o, l, o / l}'
  awk -v w="$w" -v o="${best_inc[$w]}" -v l="${best_lmp[$w]}" \
    'BEGIN {printf "best, %d worker(s): ours with the incremental Mindlin form (LAMMPS\47s) %.3g against LAMMPS %.3g: ratio %.2f\n", w, o, l, o / l}'
  awk -v w="$w" -v o="${best_paper[$w]}" -v l="${best_lmp[$w]}" \
    'BEGIN {printf "best, %d worker(s): ours with the paper physics %.3g against LAMMPS Hertz-Mindlin %.3g: ratio %.2f\n", w, o, l, o / l}'
done
