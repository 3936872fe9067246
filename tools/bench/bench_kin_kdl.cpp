// The Orocos KDL side of the kinematics benchmark (see bench_kin.c).
#include "bench_kin.h"

#include <algorithm>
#include <memory>
#include <time.h>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainiksolvervel_pinv_givens.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

namespace {

struct Kdl {
    KDL::Chain chain;
    unsigned n = 0;
    std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
    std::unique_ptr<KDL::ChainJntToJacSolver> jac;
    std::unique_ptr<KDL::ChainIkSolverVel_pinv> pinv;
    std::unique_ptr<KDL::ChainIkSolverVel_wdls> wdls;
    std::unique_ptr<KDL::ChainIkSolverVel_pinv_givens> givens;
};

Kdl g;

double now_ns()
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

// Keeps results observable so the optimiser cannot drop the calls.
volatile double g_sink;

} // namespace

extern "C" int bk_kdl_init(const bk_dh_t *rows, int n, const bk_dh_t *tool)
{
    g.chain = KDL::Chain();
    for (int i = 0; i < n; i++) {
        // KDL::Frame::DH is the standard convention Rz(θ)·Tz(d)·Tx(a)·Rx(α); the joint turns
        // about the segment root's z before the tip frame, so a θ offset goes into the tip.
        g.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                        KDL::Frame::DH(rows[i].a, rows[i].alpha, rows[i].d, rows[i].theta)));
    }
    g.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None),
                                    KDL::Frame::DH(tool->a, tool->alpha, tool->d, tool->theta)));
    g.n = g.chain.getNrOfJoints();
    if ((int)g.n != n) {
        return -1;
    }
    g.fk.reset(new KDL::ChainFkSolverPos_recursive(g.chain));
    g.jac.reset(new KDL::ChainJntToJacSolver(g.chain));
    g.pinv.reset(new KDL::ChainIkSolverVel_pinv(g.chain));
    g.wdls.reset(new KDL::ChainIkSolverVel_wdls(g.chain));
    g.givens.reset(new KDL::ChainIkSolverVel_pinv_givens(g.chain));
    return 0;
}

static void load(KDL::JntArray &a, const double *q)
{
    for (unsigned i = 0; i < g.n; i++) {
        a(i) = q[i];
    }
}

extern "C" void bk_kdl_fk(const double *q, double *p)
{
    KDL::JntArray a(g.n);
    load(a, q);
    KDL::Frame f;
    g.fk->JntToCart(a, f);
    for (int i = 0; i < 3; i++) {
        p[i] = f.p(i);
    }
}

static KDL::Twist twist_of(const double *t)
{
    return KDL::Twist(KDL::Vector(t[0], t[1], t[2]), KDL::Vector(t[3], t[4], t[5]));
}

static int run_op(int op, const KDL::JntArray &a, const KDL::Twist &v, KDL::JntArray &qd, KDL::Frame &f,
                  KDL::Jacobian &J)
{
    switch (op) {
    case BK_KDL_FK:
        return g.fk->JntToCart(a, f);
    case BK_KDL_JAC:
        return g.jac->JntToJac(a, J);
    case BK_KDL_PINV:
        return g.pinv->CartToJnt(a, v, qd);
    case BK_KDL_WDLS:
        return g.wdls->CartToJnt(a, v, qd);
    case BK_KDL_PINV_GIVENS:
        return g.givens->CartToJnt(a, v, qd);
    default:
        return -1;
    }
}

extern "C" int bk_kdl_solve(int op, const double *q, const double *twist, double *qdot)
{
    KDL::JntArray a(g.n), qd(g.n);
    load(a, q);
    KDL::Frame f;
    KDL::Jacobian J(g.n);
    int rc = run_op(op, a, twist_of(twist), qd, f, J);
    for (unsigned i = 0; i < g.n; i++) {
        qdot[i] = qd(i);
    }
    return rc;
}

extern "C" void bk_kdl_time(int op, const double *q, int nconf, const double *twist, int block, int passes,
                            double *median_ns)
{
    std::vector<KDL::JntArray> qs((size_t)nconf, KDL::JntArray(g.n));
    for (int c = 0; c < nconf; c++) {
        load(qs[(size_t)c], q + (size_t)c * g.n);
    }
    KDL::Twist v = twist_of(twist);
    KDL::JntArray qd(g.n);
    KDL::Frame f;
    KDL::Jacobian J(g.n);
    std::vector<double> per_call;
    for (int p = 0; p < passes; p++) {
        for (int c0 = 0; c0 + block <= nconf; c0 += block) {
            double t0 = now_ns();
            for (int c = c0; c < c0 + block; c++) {
                run_op(op, qs[(size_t)c], v, qd, f, J);
            }
            double t1 = now_ns();
            per_call.push_back((t1 - t0) / block);
            g_sink = qd(0) + f.p(0) + J(0, 0);
        }
    }
    std::nth_element(per_call.begin(), per_call.begin() + (long)per_call.size() / 2, per_call.end());
    *median_ns = per_call[per_call.size() / 2];
}

extern "C" const char *bk_kdl_op_name(int op)
{
    static const char *const names[BK_KDL_N_OPS] = {"ChainFkSolverPos_recursive", "ChainJntToJacSolver",
                                                    "ChainIkSolverVel_pinv", "ChainIkSolverVel_wdls",
                                                    "ChainIkSolverVel_pinv_givens"};
    return op >= 0 && op < BK_KDL_N_OPS ? names[op] : "?";
}
