#include "flexarm/sim/plant.hpp"

namespace flexarm::sim {

#ifndef FLEXARM_SIM_HAVE_MUJOCO
std::unique_ptr<Plant> make_mujoco_plant(std::string& error) {
  error = "the MuJoCo plant (target flexarm_plant) is not built into this flexarm-sim; use --plant model";
  return nullptr;
}
#endif

std::unique_ptr<Plant> make_plant(const SimConfig& cfg, std::string& error) {
  error.clear();
  if (cfg.plant == PlantKind::kModel) return make_model_plant(cfg.plant_arm.value_or(cfg.arm));
  if (cfg.plant_arm) {
    error =
        "the MuJoCo plant loads its fixed model (plant_sim/model/flexarm.xml): other plant parameters need --plant "
        "model";
    return nullptr;
  }
  return make_mujoco_plant(error);
}

}  // namespace flexarm::sim
