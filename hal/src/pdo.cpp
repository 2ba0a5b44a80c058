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
DecodeStatus check(const CanFrame& f, const Def& d, NodeId node) {
  if (f.id != d.cob_id(node)) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;
  if (f.len != d.dlc) return DecodeStatus::kWrongLen;
  return DecodeStatus::kOk;
}
}  // namespace

void encode_into(CanFrame& f, NodeId node, const TorqueCommand& m) {
  set_classical(f, kDriveRpdo1.cob_id(node), kDriveRpdo1.dlc);
  le::put_i16(f.data.data(), m.target_torque_permille);
}
void encode_into(CanFrame& f, NodeId node, const Control& m) {
  set_classical(f, kDriveRpdo2.cob_id(node), kDriveRpdo2.dlc);
  le::put_u16(f.data.data(), m.controlword);
}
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

DecodeStatus decode(const CanFrame& f, NodeId node, TorqueCommand& out) {
  if (const auto st = check(f, kDriveRpdo1, node); st != DecodeStatus::kOk) return st;
  const std::int16_t t = le::get_i16(f.data.data());
  if (t == units::kInt16Invalid) return DecodeStatus::kOutOfRange;
  out.target_torque_permille = t;
  return DecodeStatus::kOk;
}
DecodeStatus decode(const CanFrame& f, NodeId node, Control& out) {
  if (const auto st = check(f, kDriveRpdo2, node); st != DecodeStatus::kOk) return st;
  out.controlword = le::get_u16(f.data.data());
  return DecodeStatus::kOk;
}
DecodeStatus decode(const CanFrame& f, NodeId node, Feedback& out) {
  if (const auto st = check(f, kDriveTpdo1, node); st != DecodeStatus::kOk) return st;
  const std::int16_t v = le::get_i16(&f.data[4]);
  const std::int16_t t = le::get_i16(&f.data[6]);
  if (v == units::kInt16Invalid || t == units::kInt16Invalid) return DecodeStatus::kOutOfRange;
  out.position_counts = le::get_i32(f.data.data());
  out.velocity_lsb = v;
  out.torque_permille = t;
  return DecodeStatus::kOk;
}
DecodeStatus decode(const CanFrame& f, NodeId node, Status& out) {
  if (const auto st = check(f, kDriveTpdo2, node); st != DecodeStatus::kOk) return st;
  out.statusword = le::get_u16(f.data.data());
  return DecodeStatus::kOk;
}
DecodeStatus decode(const CanFrame& f, NodeId node, Deflection& out) {
  if (const auto st = check(f, kGaugeTpdo1, node); st != DecodeStatus::kOk) return st;
  out.deflection_lsb = le::get_i32(f.data.data());
  // The gauge's "sensor fault" value (units::kInt32Invalid): not a deflection.
  return out.deflection_lsb == units::kInt32Invalid ? DecodeStatus::kOutOfRange : DecodeStatus::kOk;
}

}  // namespace flexarm::hal::pdo
