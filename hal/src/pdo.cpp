#include "flexarm/hal/pdo.hpp"

#include "flexarm/hal/bytes.hpp"
#include "flexarm/hal/units.hpp"

namespace flexarm::hal::pdo {

namespace {
CanFrame frame_for(const Def& d, NodeId node) {
  CanFrame f{};
  f.id = d.cob_id(node);
  f.len = d.dlc;
  return f;
}
}  // namespace

CanFrame encode(NodeId node, const TorqueCommand& m) {
  CanFrame f{};
  encode_into(f, node, m);
  return f;
}
CanFrame encode(NodeId node, const Control& m) {
  CanFrame f{};
  encode_into(f, node, m);
  return f;
}
CanFrame encode(NodeId node, const Feedback& m) {
  CanFrame f = frame_for(kDriveTpdo1, node);
  le::put_i32(f.data.data(), m.position_counts);
  le::put_i16(&f.data[4], m.velocity_lsb);
  le::put_i16(&f.data[6], m.torque_permille);
  return f;
}
CanFrame encode(NodeId node, const Status& m) {
  CanFrame f = frame_for(kDriveTpdo2, node);
  le::put_u16(f.data.data(), m.statusword);
  return f;
}
CanFrame encode(NodeId node, const Deflection& m) {
  CanFrame f = frame_for(kGaugeTpdo1, node);
  le::put_i32(f.data.data(), m.deflection_lsb);
  return f;
}

}  // namespace flexarm::hal::pdo
