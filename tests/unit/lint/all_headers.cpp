// Lint-only translation unit: includes every firmware/ and hal/ header that is under
// static analysis (explicit list; new headers are added here when their owner is ready
// for lint). Also checks that each header is self-contained enough to be included first.
#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/controller_loop.hpp"
#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/cycle_bus.hpp"
#include "flexarm/fw/cycle_config.hpp"
#include "flexarm/fw/cycle_estimate.hpp"
#include "flexarm/fw/cycle_fault.hpp"
#include "flexarm/fw/cycle_monitor.hpp"
#include "flexarm/fw/float_trig.hpp"
#include "flexarm/fw/lockstep_runner.hpp"
#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "flexarm/fw/raw_units.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/trajectory.hpp"
#include "flexarm/fw/types.hpp"
#include "flexarm/hal/bus_budget.hpp"
#include "flexarm/hal/bytes.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/joint_drive.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/hal/monitor.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/canopen_slave/sdo_server.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"
#include "flexarm/hal/trace_can_port.hpp"
#include "flexarm/hal/units.hpp"
#include "flexarm/hal/units_si.hpp"

// Instantiate the class templates of the headers so their member functions are analysed.
template class flexarm::hal::Ring<flexarm::hal::CanFrame, 8>;
template class flexarm::fw::LockstepRunner<double>;
template class flexarm::fw::TraceReplayPlatform<flexarm::hal::TraceCanPort>;
