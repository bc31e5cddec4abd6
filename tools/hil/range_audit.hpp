// The range audit (biped-inproc --range-audit FILE; docs/fixed_point.md):
// the minimum, the maximum and the mean magnitude of every quantity of the
// core's state and outputs that a fixed-point build would have to hold,
// over the walking cycles of a session (one leg's of each per-leg pair). It reads the node's
// state directly, which only the in-process runner can.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

extern "C" {
#include "fw_app.h"
}

namespace audit {

struct Field {
    const char* name;
    const char* unit;
    double bound_lo, bound_hi;      // the documented bound (NaN: none documented)
    float (*value)(const fw_app_t&);
};

const std::vector<Field>& fields();

class RangeAudit {
public:
    explicit RangeAudit(const std::string& path);   // "" records nothing
    ~RangeAudit();
    RangeAudit(const RangeAudit&) = delete;
    RangeAudit& operator=(const RangeAudit&) = delete;
    // One cycle; walking cycles inside the plant's model only (a fallen
    // robot's flailing decides no range).
    void observe(const fw_app_t& app, bool in_model);
    void write();                                     // the CSV: one row per field

private:
    std::string path_;
    long long cycles_ = 0;
    std::vector<double> lo_, hi_, sum_abs_;
};

}  // namespace audit
