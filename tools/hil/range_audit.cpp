#include "range_audit.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

extern "C" {
#include "qreal.h"
}

namespace audit {

namespace {

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

// The documented bounds: the estimator's clamps, the torque limits, the
// compensator's ranges (their params_default) and the wire's (protocol/biped.dbc);
// nothing else has one.
#define EST(field, unit, lo, hi) { "est." #field, unit, lo, hi, [](const fw_app_t& a) { return a.est.out.field; } }
#define REF(expr, name, unit) { "ref." name, unit, kNone, kNone, [](const fw_app_t& a) { return a.ref.expr; } }
#define OUT(expr, name, unit, lo, hi) { "walk." name, unit, lo, hi, [](const fw_app_t& a) { return a.walk_out.expr; } }
#define ZC(expr, name, unit, lo, hi) \
    { "comp." name, unit, lo, hi, [](const fw_app_t& a) { return qr_to_real(a.expr); } }
#define SA(field, unit) { "step." #field, unit, kNone, kNone, [](const fw_app_t& a) { return a.sa.field; } }

const std::vector<Field> kFields = {
    EST(base_x_m, "m", -1000, 1000), EST(base_z_m, "m", -1000, 1000), EST(pitch_rad, "rad", kNone, kNone),
    EST(vx_m_s, "m/s", -10, 10), EST(vz_m_s, "m/s", -10, 10), EST(wy_rad_s, "rad/s", kNone, kNone),
    EST(ax_m_s2, "m/s2", -300, 300), EST(az_m_s2, "m/s2", -300, 300),
    EST(ankle_x_m[0], "m", -1000, 1000), EST(ankle_z_m[0], "m", -1000, 1000),
    REF(base.x_m, "base_x_m", "m"), REF(base.z_m, "base_z_m", "m"), REF(base.xd_m_s, "base_xd_m_s", "m/s"),
    REF(base.zd_m_s, "base_zd_m_s", "m/s"), REF(base.xdd_m_s2, "base_xdd_m_s2", "m/s2"),
    REF(base.zdd_m_s2, "base_zdd_m_s2", "m/s2"),
    REF(foot[0].x_m, "foot_x_m", "m"), REF(foot[0].z_m, "foot_z_m", "m"), REF(foot[0].xd_m_s, "foot_xd_m_s", "m/s"),
    REF(foot[0].zd_m_s, "foot_zd_m_s", "m/s"), REF(foot[0].xdd_m_s2, "foot_xdd_m_s2", "m/s2"),
    REF(foot[0].zdd_m_s2, "foot_zdd_m_s2", "m/s2"), REF(u_m_s2, "u_m_s2", "m/s2"),
    REF(swing_com_xdd_m_s2, "swing_com_xdd_m_s2", "m/s2"), REF(swing_com_zdd_m_s2, "swing_com_zdd_m_s2", "m/s2"),
    OUT(tau_nm[0], "tau_hip_nm", "N.m", -60, 60), OUT(tau_nm[1], "tau_knee_nm", "N.m", -80, 80),
    OUT(tau_nm[2], "tau_ankle_nm", "N.m", -20, 20),
    OUT(base_acc_cmd[0], "base_acc_x_m_s2", "m/s2", kNone, kNone),
    OUT(base_acc_cmd[1], "base_acc_z_m_s2", "m/s2", kNone, kNone),
    OUT(base_acc_cmd[2], "base_acc_pitch_rad_s2", "rad/s2", kNone, kNone),
    OUT(foot_acc_cmd[0][0], "foot_acc_x_m_s2", "m/s2", kNone, kNone),
    OUT(foot_acc_cmd[0][1], "foot_acc_z_m_s2", "m/s2", kNone, kNone),
    OUT(foot_acc_cmd[0][2], "foot_acc_pitch_rad_s2", "rad/s2", kNone, kNone),
    // Lambda_ii = 1 / mobility, the mobility floored to [1e-3, 1e4]; 0 for the supporting leg.
    OUT(foot_mass[0][0], "foot_mass_x_kg", "kg", 0, 1e3), OUT(foot_mass[0][1], "foot_mass_z_kg", "kg", 0, 1e3),
    OUT(foot_mass[0][2], "foot_inertia_kgm2", "kg.m2", 0, 1e3),
    OUT(foot_damping[0][0], "foot_damping_x_ns_m", "N.s/m", kNone, kNone),
    OUT(foot_damping[0][1], "foot_damping_z_ns_m", "N.s/m", kNone, kNone),
    OUT(foot_damping[0][2], "foot_damping_pitch_nms", "N.m.s", kNone, kNone),
    OUT(support_wrench.fx_n, "support_fx_n", "N", kNone, kNone),
    OUT(support_wrench.fz_n, "support_fz_n", "N", kNone, kNone),
    OUT(support_wrench.my_nm, "support_my_nm", "N.m", kNone, kNone),
    OUT(free_wrench[0].fz_n, "free_fz_n", "N", kNone, kNone),
    OUT(dcm.xi_m, "dcm_xi_m", "m", kNone, kNone), OUT(dcm.cop_cmd_m, "dcm_cop_m", "m", kNone, kNone),
    { "zmp.rel_m", "m", -3, 3, [](const fw_app_t& a) { return a.zmp_rel_m; } },
    ZC(zc.dz_m, "dz_m", "m", -0.06, 0.03), ZC(zc.dzd_m_s, "dzd_m_s", "m/s", kNone, kNone),
    ZC(zc_out.dzdd_m_s2, "dzdd_m_s2", "m/s2", -6, 6), ZC(zc_out.e_acc_m_s2, "e_acc_m_s2", "m/s2", -30, 30),
    ZC(zc.ret_c2, "return_c2_m_s2", "m/s2", kNone, kNone), ZC(zc.ret_c3, "return_c3_m_s3", "m/s3", kNone, kNone),
    SA(off_m[0], "m"), SA(base_off_m, "m"), SA(delta_m, "m"), SA(delta_rate_m_s, "m/s"),
    SA(delta_acc_m_s2, "m/s2"), SA(xi_err_m, "m"),
};

#undef EST
#undef REF
#undef OUT
#undef ZC
#undef SA

}  // namespace

const std::vector<Field>& fields() { return kFields; }

RangeAudit::RangeAudit(const std::string& path)
    : path_(path),
      lo_(kFields.size(), std::numeric_limits<double>::infinity()),
      hi_(kFields.size(), -std::numeric_limits<double>::infinity()),
      sum_abs_(kFields.size(), 0.0) {
    if (path_.empty()) return;
    // Fail now, not after the session: the file must be writable.
    std::FILE* f = std::fopen(path_.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    std::fclose(f);
}

RangeAudit::~RangeAudit() = default;

void RangeAudit::observe(const fw_app_t& app, bool in_model) {
    if (path_.empty() || app.state != FW_STATE_WALK || !in_model) return;
    ++cycles_;
    for (size_t i = 0; i < kFields.size(); ++i) {
        const double v = kFields[i].value(app);
        if (v < lo_[i]) lo_[i] = v;
        if (v > hi_[i]) hi_[i] = v;
        sum_abs_[i] += std::fabs(v);
    }
}

void RangeAudit::write() {
    if (path_.empty()) return;
    std::FILE* f = std::fopen(path_.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    std::fprintf(f, "quantity,unit,cycles,min,max,mean_abs,bound_lo,bound_hi\n");
    for (size_t i = 0; i < kFields.size(); ++i) {
        const Field& d = kFields[i];
        std::fprintf(f, "%s,%s,%lld,%.9g,%.9g,%.9g,%.9g,%.9g\n", d.name, d.unit, cycles_, cycles_ ? lo_[i] : 0.0,
                     cycles_ ? hi_[i] : 0.0, cycles_ ? sum_abs_[i] / static_cast<double>(cycles_) : 0.0, d.bound_lo, d.bound_hi);
    }
    std::fclose(f);
}

}  // namespace audit
