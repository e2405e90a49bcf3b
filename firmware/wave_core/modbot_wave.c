/* modbot wave-controller core; see modbot_wave.h for why each function exists. */
#include "modbot_wave.h"

#include <math.h>

double modbot_clamp(double x, double lo, double hi)
{
    if (!(x >= lo)) { /* also catches NaN */
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

double modbot_wave_setpoint(const modbot_joint *j, double t)
{
    double theta = j->amplitude * sin(j->frequency * t + j->phase) + j->offset;
    return modbot_clamp(theta, j->joint_min, j->joint_max);
}

double modbot_servo_angle(int direction, double zero_offset, double joint_rad)
{
    return (direction < 0 ? -joint_rad : joint_rad) + zero_offset;
}

/* Nearest integer, ties to even (numpy.rint's rule), for 0 <= x: written out because
 * avr-libc has no rint() and the core must build for every Arduino board. x - floor(x) is exact. */
static double modbot_round_half_even(double x)
{
    double f = floor(x);
    double d = x - f;
    if (d > 0.5 || (d == 0.5 && fmod(f, 2.0) != 0.0)) {
        return f + 1.0;
    }
    return f;
}

int32_t modbot_rad_to_ticks(modbot_family family, int direction, double zero_offset,
                            double joint_rad)
{
    double centre, rad_per_tick, max_tick, ticks;
    switch (family) {
    case MODBOT_FAMILY_AX:
        centre = MODBOT_AX_CENTRE;
        rad_per_tick = MODBOT_AX_RAD_PER_TICK;
        max_tick = MODBOT_AX_MAX_TICK;
        break;
    case MODBOT_FAMILY_XL430:
        centre = MODBOT_XL430_CENTRE;
        rad_per_tick = MODBOT_XL430_RAD_PER_TICK;
        max_tick = MODBOT_XL430_MAX_TICK;
        break;
    default:
        return -1;
    }
    if (joint_rad != joint_rad) { /* NaN: hold the calibrated joint zero, not a tick extreme */
        joint_rad = 0.0;
    }
    ticks = centre + modbot_servo_angle(direction, zero_offset, joint_rad) / rad_per_tick;
    /* Clamp, then the nearest tick (ties to even; the same as rounding first, since the
     * ends are whole ticks): no out-of-range goal ever leaves the board. */
    ticks = modbot_round_half_even(modbot_clamp(ticks, 0.0, max_tick));
    return (int32_t)ticks;
}

double modbot_ticks_to_rad(modbot_family family, int direction, double zero_offset,
                           int32_t ticks)
{
    double servo_rad;
    switch (family) {
    case MODBOT_FAMILY_AX:
        servo_rad = ((double)ticks - MODBOT_AX_CENTRE) * MODBOT_AX_RAD_PER_TICK;
        break;
    case MODBOT_FAMILY_XL430:
        servo_rad = ((double)ticks - MODBOT_XL430_CENTRE) * MODBOT_XL430_RAD_PER_TICK;
        break;
    default:
        return 0.0;
    }
    servo_rad -= zero_offset;
    return direction < 0 ? -servo_rad : servo_rad;
}

int32_t modbot_joint_ticks(const modbot_joint *j, modbot_family family, double joint_rad)
{
    double q = modbot_clamp(joint_rad, j->joint_min, j->joint_max);
    if (joint_rad != joint_rad) {
        q = 0.0; /* NaN: hold the joint zero rather than a limit */
    }
    return modbot_rad_to_ticks(family, j->direction, j->zero_offset, q);
}

double modbot_ramp(double from, double to, double t, double duration)
{
    double s;
    if (duration <= 0.0 || t >= duration) {
        return to;
    }
    if (t <= 0.0) {
        return from;
    }
    s = 0.5 - 0.5 * cos(MODBOT_PI * t / duration);
    return from + (to - from) * s;
}
