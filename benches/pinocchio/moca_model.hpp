// The MOCA model for the C++ references: Pinocchio's own URDF parser for the arm, the base built
// with Pinocchio's joints (PX, PY, RZ) carrying the chassis, appended at the mount. The 16 numbers:
// mount x y z roll pitch yaw, chassis mass, com x y z, inertia ixx iyy izz ixy ixz iyz (moca.ron).
#pragma once
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

inline pinocchio::Model moca_model(const char* urdf, const double a[16]) {
  namespace pin = pinocchio;
  pin::Model base;
  const pin::SE3 I = pin::SE3::Identity();
  auto jx = base.addJoint(0, pin::JointModelPX(), I, "base_x");
  auto jy = base.addJoint(jx, pin::JointModelPY(), I, "base_y");
  auto jyaw = base.addJoint(jy, pin::JointModelRZ(), I, "base_yaw");
  Eigen::Matrix3d inertia;
  inertia << a[10], a[13], a[14], a[13], a[11], a[15], a[14], a[15], a[12];
  base.appendBodyToJoint(jyaw, pin::Inertia(a[6], Eigen::Vector3d(a[7], a[8], a[9]), inertia), I);
  auto fid = base.addFrame(pin::Frame("moca_base", jyaw, I, pin::BODY));
  pin::Model arm;
  pin::urdf::buildModel(urdf, arm);
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(a[5], Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(a[4], Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(a[3], Eigen::Vector3d::UnitX())).toRotationMatrix();
  pin::SE3 mount(rot, Eigen::Vector3d(a[0], a[1], a[2]));
  pin::Model model;
  pin::appendModel(base, arm, fid, mount, model);
  return model;
}
