// MuJoCo plant: see mujoco_plant.hpp and docs/plant.md.
#include "flexarm/plant/mujoco_plant.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#ifndef FLEXARM_PLANT_MODEL_PATH
#error "FLEXARM_PLANT_MODEL_PATH must point at plant_sim/model/flexarm.xml"
#endif

namespace flexarm::plant {

namespace {

constexpr int kNv = 4;
constexpr std::array<const char*, 4> kJointNames{"base_x", "q1", "q2", "q3"};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

int bad_state_warnings(const mjData* d) {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number + d->warning[mjWARN_BADQACC].number;
}

}  // namespace

std::string default_model_path() { return FLEXARM_PLANT_MODEL_PATH; }

struct MujocoPlant::Impl {
  ModelPtr model;
  DataPtr data;
  DataPtr scratch;  // for evaluations at arbitrary states
  int site_tip = -1;
  int jnt_q1 = -1;
  std::array<double, kNv> damping0{};  // dof_damping as loaded
  double stiffness0 = 0.0;             // jnt_stiffness[base_x] as loaded
  bool damping_on = true;
  bool stiffness_on = true;

  // qpos/qvel addresses: the load check guarantees qpos[i] = qvel[i] = coordinate i.
  static void write_state(const mjModel* m, mjData* d, const State& s) {
    (void)m;
    d->qpos[0] = s.base_x_m;
    d->qvel[0] = s.base_v_m_s;
    for (int i = 0; i < 3; ++i) {
      d->qpos[i + 1] = s.q_rad[static_cast<std::size_t>(i)];
      d->qvel[i + 1] = s.qd_rad_s[static_cast<std::size_t>(i)];
    }
  }

  // Scratch data at state s, zero applied force, everything of mj_forward computed.
  const mjData* eval(const State& s) const {
    mjData* d = scratch.get();
    mj_resetData(model.get(), d);
    write_state(model.get(), d, s);
    mj_forward(model.get(), d);
    return d;
  }

  std::array<double, 2> tip(const mjData* d) const {
    const mjtNum* p = d->site_xpos + 3 * static_cast<std::ptrdiff_t>(site_tip);
    const mjtNum* a = d->xanchor + 3 * static_cast<std::ptrdiff_t>(jnt_q1);
    return {p[0] - a[0], p[1] - a[1]};
  }
};

MujocoPlant::MujocoPlant(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MujocoPlant::~MujocoPlant() = default;

MujocoPlant::LoadResult MujocoPlant::load(const std::string& model_path) {
  LoadResult r;
  std::error_code ec;
  if (model_path.empty()) {
    r.error = "plant model: empty path";
    return r;
  }
  if (!std::filesystem::is_regular_file(model_path, ec)) {
    r.error = "plant model: no such file: " + model_path;
    return r;
  }
  std::array<char, 1024> err{};
  ModelPtr m(mj_loadXML(model_path.c_str(), nullptr, err.data(), static_cast<int>(err.size())));
  if (!m) {
    r.error = "plant model: MuJoCo could not load " + model_path + ": " + std::string(err.data());
    return r;
  }
  std::ostringstream bad;
  if (m->nq != kNv || m->nv != kNv || m->njnt != kNv) {
    bad << "expected 4 joints with nq = nv = 4, got njnt=" << m->njnt << " nq=" << m->nq << " nv=" << m->nv << "; ";
  } else {
    for (int i = 0; i < kNv; ++i) {
      const int id = mj_name2id(m.get(), mjOBJ_JOINT, kJointNames[static_cast<std::size_t>(i)]);
      const int want_type = i == 0 ? mjJNT_SLIDE : mjJNT_HINGE;
      if (id != i) {
        bad << "joint '" << kJointNames[static_cast<std::size_t>(i)] << "' missing or not joint #" << i << "; ";
      } else if (m->jnt_type[id] != want_type || m->jnt_qposadr[id] != i || m->jnt_dofadr[id] != i) {
        bad << "joint '" << kJointNames[static_cast<std::size_t>(i)] << "' has the wrong type or address; ";
      }
    }
  }
  const int site = mj_name2id(m.get(), mjOBJ_SITE, "tip");
  if (site < 0) bad << "site 'tip' missing; ";
  if (!(m->opt.timestep > 0.0)) bad << "timestep must be positive; ";
  if (!bad.str().empty()) {
    r.error = "plant model: " + model_path + " is not a flexarm model: " + bad.str();
    return r;
  }

  auto impl = std::make_unique<Impl>();
  impl->data.reset(mj_makeData(m.get()));
  impl->scratch.reset(mj_makeData(m.get()));
  if (!impl->data || !impl->scratch) {
    r.error = "plant model: mj_makeData failed";
    return r;
  }
  impl->site_tip = site;
  impl->jnt_q1 = 1;
  for (int i = 0; i < kNv; ++i) impl->damping0[static_cast<std::size_t>(i)] = m->dof_damping[i];
  impl->stiffness0 = m->jnt_stiffness[0];
  impl->model = std::move(m);
  r.plant.reset(new MujocoPlant(std::move(impl)));
  r.plant->reset({0.0, 0.0, 0.0});
  return r;
}

void MujocoPlant::reset(const Joint3& q0_rad, double base_x_m, double base_v_m_s, const Joint3& qd0_rad_s) {
  mjData* d = impl_->data.get();
  mj_resetData(impl_->model.get(), d);
  Impl::write_state(impl_->model.get(), d, State{base_x_m, base_v_m_s, q0_rad, qd0_rad_s});
  mj_forward(impl_->model.get(), d);
}

Status MujocoPlant::step(const Joint3& tau_Nm, double period_s) {
  const mjModel* m = impl_->model.get();
  mjData* d = impl_->data.get();
  const double dt = m->opt.timestep;
  if (!std::isfinite(period_s) || !(period_s > 0.0)) {
    return Status::failure("step: period must be positive and finite");
  }
  const double n_real = period_s / dt;
  const double n_round = std::round(n_real);
  if (n_round < 1.0 || std::abs(n_real - n_round) > 1e-9 * n_round) {
    std::ostringstream os;
    os << "step: period " << period_s << " s is not a positive integer multiple of the timestep " << dt << " s";
    return Status::failure(os.str());
  }
  for (double t : tau_Nm) {
    if (!std::isfinite(t)) return Status::failure("step: non-finite torque");
  }
  const long n = static_cast<long>(n_round);
  // Torque enters as an applied generalized force on the hinge dofs, held over the period
  // (zero-order hold). The MJCF's motors (for interactive use) stay at ctrl = 0.
  d->qfrc_applied[0] = 0.0;
  for (int i = 0; i < 3; ++i) d->qfrc_applied[i + 1] = tau_Nm[static_cast<std::size_t>(i)];
  const int warn0 = bad_state_warnings(d);
  for (long k = 0; k < n; ++k) mj_step(m, d);
  // Derived quantities (qacc, positions) at the final state, same held torque.
  mj_forward(m, d);
  if (bad_state_warnings(d) != warn0) {
    return Status::failure(
        "step: MuJoCo flagged a huge or non-finite state (simulation unstable) and reset "
        "its data; reset the plant");
  }
  for (int i = 0; i < kNv; ++i) {
    if (!std::isfinite(d->qpos[i]) || !std::isfinite(d->qvel[i]) || !std::isfinite(d->qacc[i])) {
      return Status::failure("step: non-finite state; reset");
    }
  }
  return Status::success();
}

double MujocoPlant::time_s() const { return impl_->data->time; }
double MujocoPlant::base_x_m() const { return impl_->data->qpos[0]; }
double MujocoPlant::base_v_m_s() const { return impl_->data->qvel[0]; }
double MujocoPlant::base_a_m_s2() const { return impl_->data->qacc[0]; }

Joint3 MujocoPlant::q_rad() const {
  const mjData* d = impl_->data.get();
  return {d->qpos[1], d->qpos[2], d->qpos[3]};
}
Joint3 MujocoPlant::qd_rad_s() const {
  const mjData* d = impl_->data.get();
  return {d->qvel[1], d->qvel[2], d->qvel[3]};
}
Joint3 MujocoPlant::qdd_rad_s2() const {
  const mjData* d = impl_->data.get();
  return {d->qacc[1], d->qacc[2], d->qacc[3]};
}
State MujocoPlant::state() const { return {base_x_m(), base_v_m_s(), q_rad(), qd_rad_s()}; }

std::array<double, 2> MujocoPlant::tip_position_m() const { return impl_->tip(impl_->data.get()); }
double MujocoPlant::timestep_s() const { return impl_->model->opt.timestep; }

Mat4 MujocoPlant::mass_matrix(const State& s) const {
  const mjData* d = impl_->eval(s);
  std::array<mjtNum, static_cast<std::size_t>(kNv) * kNv> full{};
  mj_fullM(impl_->model.get(), full.data(), d->qM);
  Mat4 out;
  for (int r = 0; r < kNv; ++r) {
    for (int c = 0; c < kNv; ++c) out(r, c) = full[static_cast<std::size_t>(r) * kNv + static_cast<std::size_t>(c)];
  }
  return out;
}

Vec4 MujocoPlant::bias(const State& s) const {
  const mjData* d = impl_->eval(s);
  return Eigen::Map<const Vec4>(d->qfrc_bias);
}

Vec4 MujocoPlant::passive(const State& s) const {
  const mjData* d = impl_->eval(s);
  return Eigen::Map<const Vec4>(d->qfrc_passive);
}

std::array<double, 2> MujocoPlant::tip_position_m(const State& s) const { return impl_->tip(impl_->eval(s)); }

Mat23 MujocoPlant::tip_jacobian(const State& s) const {
  const mjData* d = impl_->eval(s);
  std::array<mjtNum, std::size_t{3} * kNv> jacp{};
  mj_jacSite(impl_->model.get(), d, jacp.data(), nullptr, impl_->site_tip);
  Mat23 j;
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) j(r, c) = jacp[static_cast<std::size_t>(r) * kNv + static_cast<std::size_t>(c) + 1];
  }
  return j;
}

double MujocoPlant::kinetic_energy_J(const State& s) const {
  const Mat4 mm = mass_matrix(s);
  const Vec4 v(s.base_v_m_s, s.qd_rad_s[0], s.qd_rad_s[1], s.qd_rad_s[2]);
  return 0.5 * v.dot(mm * v);
}

double MujocoPlant::potential_energy_J(const State& s) const {
  const double k = impl_->model->jnt_stiffness[0];
  const double dx = s.base_x_m - impl_->model->qpos_spring[0];
  return 0.5 * k * dx * dx;
}

double MujocoPlant::total_energy_J(const State& s) const { return kinetic_energy_J(s) + potential_energy_J(s); }

double MujocoPlant::momentum_x_Ns(const State& s) const {
  const Mat4 mm = mass_matrix(s);
  const Vec4 v(s.base_v_m_s, s.qd_rad_s[0], s.qd_rad_s[1], s.qd_rad_s[2]);
  return mm.row(0).dot(v.transpose());
}

double MujocoPlant::mujoco_energy_J() const {
  mjData* d = impl_->data.get();
  mj_energyPos(impl_->model.get(), d);
  mj_energyVel(impl_->model.get(), d);
  return d->energy[0] + d->energy[1];
}

void MujocoPlant::set_damping_enabled(bool on) {
  for (int i = 0; i < kNv; ++i) {
    impl_->model->dof_damping[i] = on ? impl_->damping0[static_cast<std::size_t>(i)] : 0.0;
  }
  impl_->damping_on = on;
  mj_forward(impl_->model.get(), impl_->data.get());
}

void MujocoPlant::set_stiffness_enabled(bool on) {
  impl_->model->jnt_stiffness[0] = on ? impl_->stiffness0 : 0.0;
  impl_->stiffness_on = on;
  mj_forward(impl_->model.get(), impl_->data.get());
}

bool MujocoPlant::damping_enabled() const { return impl_->damping_on; }
bool MujocoPlant::stiffness_enabled() const { return impl_->stiffness_on; }

}  // namespace flexarm::plant
