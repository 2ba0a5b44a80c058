// WORKAROUND (remove when fixed upstream in firmware/include/flexarm/fw/types.hpp):
// model.hpp calls Vec3::cross(), which <Eigen/Core> only declares; its definition is in
// <Eigen/Geometry>. Host test binaries include <Eigen/Dense> somewhere and so provide the
// instantiation by accident; the firmware-only cross link has no such TU and fails with
// "undefined reference to MatrixBase<Matrix<float,3,1>>::cross<...>". The real fix is
// `#include <Eigen/Geometry>` in types.hpp; until then this TU supplies the definitions.
#include <Eigen/Core>
#include <Eigen/Geometry>

template Eigen::MatrixBase<Eigen::Vector3f>::cross_product_return_type<Eigen::Vector3f>::type
Eigen::MatrixBase<Eigen::Vector3f>::cross<Eigen::Vector3f>(
    const Eigen::MatrixBase<Eigen::Vector3f>&) const;
template Eigen::MatrixBase<Eigen::Vector3d>::cross_product_return_type<Eigen::Vector3d>::type
Eigen::MatrixBase<Eigen::Vector3d>::cross<Eigen::Vector3d>(
    const Eigen::MatrixBase<Eigen::Vector3d>&) const;
