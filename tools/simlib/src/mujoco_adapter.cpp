// Adapter over plant_sim's MujocoPlant (compiled only when target flexarm_plant exists).
#include <mutex>

#include "flexarm/plant/mujoco_plant.hpp"
#include "flexarm/sim/plant.hpp"

namespace flexarm::sim {
namespace {

class MujocoAdapter final : public Plant {
 public:
  explicit MujocoAdapter(std::unique_ptr<plant::MujocoPlant> p) : p_(std::move(p)) {}
  void reset(const Joint3& q0_rad, double base_x_m, double base_v_m_s) override {
    p_->reset(q0_rad, base_x_m, base_v_m_s);
  }
  std::string step(const Joint3& tau_Nm, double period_s) override {
    const plant::Status st = p_->step(tau_Nm, period_s);
    return st.ok ? std::string() : "mujoco plant: " + st.message;
  }
  PlantState state() const override {
    PlantState s{};
    s.t_s = p_->time_s();
    s.base_x_m = p_->base_x_m();
    s.base_v_m_s = p_->base_v_m_s();
    s.base_a_m_s2 = p_->base_a_m_s2();
    s.q_rad = p_->q_rad();
    s.qd_rad_s = p_->qd_rad_s();
    return s;
  }
  std::string name() const override { return "mujoco"; }

 private:
  std::unique_ptr<plant::MujocoPlant> p_;
};

// MJCF parsing is not guaranteed thread-safe: sweep workers load one at a time.
std::mutex g_load_mutex;

}  // namespace

std::unique_ptr<Plant> make_mujoco_plant(std::string& error) {
  std::lock_guard<std::mutex> lock(g_load_mutex);
  plant::MujocoPlant::LoadResult r = plant::MujocoPlant::load();
  if (!r) {
    error = "mujoco plant: " + r.error;
    return nullptr;
  }
  error.clear();
  return std::make_unique<MujocoAdapter>(std::move(r.plant));
}

}  // namespace flexarm::sim
