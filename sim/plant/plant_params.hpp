// Every plant::Config field by name, with its unit and valid range: the
// one table behind `--param NAME=VALUE` of biped-sim and biped-inproc and
// behind the scenario files (the harness reads it with `--list-params`).
#pragma once

#include <string>

#include "plant/plant.hpp"

namespace plant {

struct ParamSpec {
    const char* name;
    const char* unit;
    double lo, hi;
    bool integer;
    double (*get)(const Config&);
    void (*set)(Config&, double);
};

const ParamSpec* param_table(int* count);
// Sets NAME=VALUE; returns an empty string or the reason it was refused.
std::string set_param(Config& cfg, const std::string& assignment);
// The table as JSON: [{"name":..., "unit":..., "min":..., "max":..., "integer":..., "default":...}, ...]
std::string params_json();
// One row of such a list, as --list-params and --list-options print it;
// `first` leaves out the separator.
std::string json_row(bool first, const char* name, const char* unit, double lo, double hi, bool integer,
                     double def);

}  // namespace plant
