// Pinocchio's C++ algorithms timed on one URDF, for scripts/dynamics_vs_pinocchio.py (which
// compiles this against the headers and libraries of the `pin` wheel and Eigen's headers from
// `cmeel-eigen`, and prints the times beside armlab's criterion figures).
//
//   pinocchio_bench URDF EE_FRAME REPS q... qd... qdd...
//
// Prints one line per case, "name nanoseconds", the best of 5 loops of REPS calls:
//   rnea, crba               the algorithms (crba fills the upper triangle, as armlab's fills M);
//   aba                      forward dynamics by the articulated-body algorithm, the qdd values
//                            read as the torque (armlab's aba/<robot>);
//   rnea_derivatives         computeRNEADerivatives (∂τ/∂q, ∂τ/∂q̇, M; armlab's
//                            rnea_derivatives/<robot>);
//   aba_derivatives          computeABADerivatives, the qdd values read as the torque (∂q̈/∂q,
//                            ∂q̈/∂q̇, M⁻¹; armlab's fd_derivatives/<robot>);
//   opspace_pose             Λ = (J M⁻¹ Jᵀ)⁻¹, J̄ = M⁻¹ Jᵀ Λ and N = I − Jᵀ J̄ᵀ from a given M
//                            and the 6×n ee Jacobian, by Cholesky (armlab's opspace/<robot>_pose);
//   opspace_state_pose       CRBA + forwardKinematics(q, q̇, 0) + the ee frame Jacobian
//                            (LOCAL_WORLD_ALIGNED) + J̇q̇ as getFrameClassicalAcceleration at zero
//                            q̈ + the same projection: like for like with armlab's
//                            opspace_state/<robot>_pose (CRBA, the task update with J̇q̇ and the
//                            singularity test, the projection). armlab's also tests σ_min(J)
//                            against a threshold, which this does not.
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <Eigen/Cholesky>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

template <typename F>
double best_ns(long reps, F&& f) {
  double best = 1e300;
  for (int loop = 0; loop < 5; ++loop) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < reps; ++i) f();
    auto t1 = std::chrono::steady_clock::now();
    double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / reps;
    if (ns < best) best = ns;
  }
  return best;
}

// Keeps the optimiser from dropping a result.
volatile double sink;

struct Projection {
  // Members, so that after the first call no buffer is allocated again (as armlab's).
  Eigen::MatrixXd mass, minv_jt, lambda, jbar, null;
  Eigen::LLT<Eigen::MatrixXd> m_llt, a_llt;
  void update(const Eigen::MatrixXd& mass_upper, const Eigen::MatrixXd& j) {
    const long n = mass_upper.cols();
    mass = mass_upper.selfadjointView<Eigen::Upper>();
    m_llt.compute(mass);
    minv_jt = m_llt.solve(j.transpose());
    a_llt.compute(j * minv_jt);
    lambda = a_llt.solve(Eigen::MatrixXd::Identity(j.rows(), j.rows()));
    jbar = minv_jt * lambda;
    null = Eigen::MatrixXd::Identity(n, n) - j.transpose() * jbar.transpose();
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s URDF EE_FRAME REPS q... qd... qdd...\n", argv[0]);
    return 2;
  }
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  pinocchio::Data data(model);
  const int nv = model.nv;
  if (argc != 4 + 3 * nv) {
    std::fprintf(stderr, "expected %d joint values (q, qd, qdd), got %d\n", 3 * nv, argc - 4);
    return 2;
  }
  const long reps = std::atol(argv[3]);
  Eigen::VectorXd q(nv), qd(nv), qdd(nv);
  for (int i = 0; i < nv; ++i) {
    q[i] = std::atof(argv[4 + i]);
    qd[i] = std::atof(argv[4 + nv + i]);
    qdd[i] = std::atof(argv[4 + 2 * nv + i]);
  }

  std::printf("rnea %.1f\n", best_ns(reps, [&] {
                pinocchio::rnea(model, data, q, qd, qdd);
                sink = data.tau[0];
              }));
  std::printf("crba %.1f\n", best_ns(reps, [&] {
                pinocchio::crba(model, data, q);
                sink = data.M(0, 0);
              }));
  std::printf("aba %.1f\n", best_ns(reps, [&] {
                pinocchio::aba(model, data, q, qd, qdd);
                sink = data.ddq[0];
              }));

  std::printf("rnea_derivatives %.1f\n", best_ns(reps, [&] {
                pinocchio::computeRNEADerivatives(model, data, q, qd, qdd);
                sink = data.dtau_dq(0, 0);
              }));
  std::printf("aba_derivatives %.1f\n", best_ns(reps, [&] {
                pinocchio::computeABADerivatives(model, data, q, qd, qdd);
                sink = data.ddq_dq(0, 0);
              }));

  // The operational-space cases need the ee frame (the 2- and 3-joint arms are timed without).
  if (!model.existFrame(argv[2])) return 0;
  const auto ee = model.getFrameId(argv[2]);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(6, nv);
  pinocchio::crba(model, data, q);
  Eigen::MatrixXd mass = data.M;
  pinocchio::computeFrameJacobian(model, data, q, ee, pinocchio::LOCAL_WORLD_ALIGNED, j);
  Projection p;
  std::printf("opspace_pose %.1f\n", best_ns(reps, [&] {
                p.update(mass, j);
                sink = p.null(0, 0);
              }));
  const Eigen::VectorXd zero_qdd = Eigen::VectorXd::Zero(nv);
  std::printf("opspace_state_pose %.1f\n", best_ns(reps, [&] {
                pinocchio::crba(model, data, q);
                pinocchio::forwardKinematics(model, data, q, qd, zero_qdd);
                pinocchio::computeFrameJacobian(model, data, q, ee,
                                                pinocchio::LOCAL_WORLD_ALIGNED, j);
                const auto jdot_qd = pinocchio::getFrameClassicalAcceleration(
                    model, data, ee, pinocchio::LOCAL_WORLD_ALIGNED);
                p.update(data.M, j);
                sink = p.null(0, 0) + jdot_qd.linear()[0];
              }));
  return 0;
}
