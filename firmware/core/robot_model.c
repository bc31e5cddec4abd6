#include "robot_model.h"

void robot_model_default(robot_model_t *m)
{
    m->base_mass_kg = R(10.0f);
    m->thigh_mass_kg = R(1.0f);
    m->thigh_len_m = R(0.3f);
    m->shank_mass_kg = R(1.0f);
    m->shank_len_m = R(0.3f);
    m->foot_mass_kg = R(1.0f);
    m->ankle_height_m = R(0.04f);
    m->gravity_m_s2 = R(9.81f);
    /* The plant's nominal shapes (docs/plant.md): the base a 0.20 x 0.30 m
     * box, thigh and shank uniform rods, the foot a uniform box as long as
     * the sole and as high as the ankle. */
    m->base_inertia_kgm2 = m->base_mass_kg * (R(0.20f) * R(0.20f) + R(0.30f) * R(0.30f)) / R(12.0f);
    m->thigh_inertia_kgm2 = m->thigh_mass_kg * m->thigh_len_m * m->thigh_len_m / R(12.0f);
    m->shank_inertia_kgm2 = m->shank_mass_kg * m->shank_len_m * m->shank_len_m / R(12.0f);
    robot_model_set_sole(m, R(0.05f), R(0.05f));
}

void robot_model_set_sole(robot_model_t *m, real_t heel_m, real_t toe_m)
{
    const real_t foot_len_m = heel_m + toe_m;
    m->sole_heel_m = heel_m;
    m->sole_toe_m = toe_m;
    m->foot_inertia_kgm2 = m->foot_mass_kg * (foot_len_m * foot_len_m + m->ankle_height_m * m->ankle_height_m) / R(12.0f);
}
