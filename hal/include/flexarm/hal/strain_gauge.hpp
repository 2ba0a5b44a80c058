// StrainGauge and StrainGaugeState live in joint_drive.hpp (one header for both
// device interfaces); this header exists so users can include what they name.
#pragma once

#include "flexarm/hal/joint_drive.hpp"
