#pragma once
// Engine<Law>, observation: energies, counts and contact lists, evaluated on copies of the
// histories so that sampling never changes the trajectory. Only integrate/engine.hpp
// includes it.
#ifndef DEM_ENGINE_PARTS
#error "a part of integrate/engine.hpp: include that instead"
#endif

namespace dem {

template <class Law>
inline Observables Engine<Law>::observe(const System& s) {
  const double t_obs0 = omp_get_wtime();
  struct AddTime {
    double& acc; double t0;
    ~AddTime() { acc += omp_get_wtime() - t0; }
  } add_time{times_.observe, t_obs0};
  const Particles& p = s.p;
  const std::size_t np = list_.size(), n = p.size();
  parallel_for(np, [&](std::size_t k) {
    obs_fn_[k] = obs_ft_[k] = obs_ov_[k] = obs_e_[k] = 0;
    if (!active_[k]) return;
    const Index a = list_.i[k], b = list_.j[k];
    const ContactGeometry g = sphere_sphere(p.x[a], p.x[b], p.r[a], p.r[b], p.v[a], p.v[b],
                                            p.w[a], p.w[b], list_.m_star[k]);
    History copy = hist_[k];
    const PairForce pf =
        g.delta > 0 ? Law::eval(g, pp_, copy, 0.0) : Law::eval_separated(g, pp_, copy);
    obs_fn_[k] = pf.fn;
    obs_ft_[k] = pf.ft;
    obs_ov_[k] = g.delta;
    obs_e_[k] = pf.energy;
  });
  Real wall_energy = 0;
  for (int w = 0; w < Walls::kCount; ++w) {
    const std::size_t nc = cand_[w].size();
    wall_fn_[w].assign(nc, 0);
    wall_ft_[w].assign(nc, 0);
    wall_ov_[w].assign(nc, 0);
    wall_e_[w].assign(nc, 0);
    parallel_for(nc, [&](std::size_t q) {
      const Index i = cand_[w][q];
      if (!wall_active_[w][i]) return;
      const ContactGeometry g = wall_geometry(s, w, i);
      History copy = wall_hist_[w][i];
      const PairForce pf =
          g.delta > 0 ? Law::eval(g, pw_, copy, 0.0) : Law::eval_separated(g, pw_, copy);
      wall_fn_[w][q] = pf.fn;
      wall_ft_[w][q] = pf.ft;
      wall_ov_[w][q] = g.delta;
      wall_e_[w][q] = pf.energy;
    });
    wall_energy += blocked_sum<Real>(nc, [&](std::size_t q) { return wall_e_[w][q]; });
  }
  Observables o;
  o.elastic_energy = blocked_sum<Real>(np, [&](std::size_t k) { return obs_e_[k]; }) + wall_energy;
  o.kinetic_energy = blocked_sum<Real>(n, [&](std::size_t i) {
    Real e = 0.5 * p.v[i].squaredNorm() / p.inv_m[i];
    if (Law::kTorque || bonds_) e += 0.5 * p.w[i].squaredNorm() / p.inv_I[i];
    return e;
  });
  if (bonds_) {
    o.bond_energy = bonds_->energy();
    o.n_bonds = bonds_->intact();
    o.n_broken_tension = bonds_->broken(BreakMode::Tension);
    o.n_broken_shear = bonds_->broken(BreakMode::Shear);
  }
  o.n_contacts = blocked_sum<long>(np, [&](std::size_t k) { return long(obs_ov_[k] > 0); });
  o.n_bridges = blocked_sum<long>(np, [&](std::size_t k) { return long(Law::bridged(hist_[k])); });
  o.n_wall_contacts = s.loads.n_top + s.loads.n_bottom + s.loads.n_die;
  return o;
}

template <class Law>
inline std::vector<ContactRecord> Engine<Law>::contacts(const System& s) const {
  std::vector<ContactRecord> out;
  for (std::size_t k = 0; k < list_.size(); ++k)
    if (active_[k])
      out.push_back({s.p.id[list_.i[k]], s.p.id[list_.j[k]], obs_fn_[k], obs_ft_[k], obs_ov_[k]});
  for (int w = 0; w < Walls::kCount; ++w)
    for (std::size_t q = 0; q < cand_[w].size(); ++q)
      if (wall_active_[w][cand_[w][q]])
        out.push_back({s.p.id[cand_[w][q]], -1 - w, wall_fn_[w][q], wall_ft_[w][q], wall_ov_[w][q]});
  return out;
}

}  // namespace dem
