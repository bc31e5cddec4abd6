/* Nominal robot parameters used by the controller (paper Table 1).
 *
 * The plant has its own copy in sim/plant/plant.hpp (the two sides of a HIL
 * setup never share code);
 * tests/test_fbd.py::test_firmware_nominal_model_matches_the_plant_table
 * checks they agree.
 */
#ifndef BIPED_CORE_ROBOT_MODEL_H
#define BIPED_CORE_ROBOT_MODEL_H

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ROBOT_NUM_JOINTS 6
#define ROBOT_LEG_JOINTS 3

enum { JOINT_HIP = 0, JOINT_KNEE = 1, JOINT_ANKLE = 2 };
enum { LEG_LEFT = 0, LEG_RIGHT = 1 };

typedef struct {
    real_t base_mass_kg;
    real_t thigh_mass_kg, thigh_len_m;
    real_t shank_mass_kg, shank_len_m;
    real_t foot_mass_kg;
    real_t ankle_height_m;   /* ankle axis above the rigid sole */
    real_t gravity_m_s2;
    /* For fbd: the base CoM is at the hip axis, the foot's at the centre of a
     * uniform box of the sole's length and the ankle height. */
    real_t sole_heel_m, sole_toe_m;     /* sole extent behind/ahead of the ankle, 0..0.2 */
    /* Pitch inertias about each body's own CoM, 0..1 kg.m2. Stored rather
     * than derived so that identified values can replace the nominal shapes. */
    real_t base_inertia_kgm2;
    real_t thigh_inertia_kgm2, shank_inertia_kgm2, foot_inertia_kgm2;
} robot_model_t;

void robot_model_default(robot_model_t *m);
/* The sole behind and ahead of the ankle, and the foot's inertia that
 * follows from it (a uniform box as long as the sole). */
void robot_model_set_sole(robot_model_t *m, real_t heel_m, real_t toe_m);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_ROBOT_MODEL_H */
