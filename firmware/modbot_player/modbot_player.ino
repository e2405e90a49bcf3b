/*
 * modbot_player: untethered playback of an evolved modbot robot.
 *
 * Board: ROBOTIS OpenCM9.04 (on-board DXL port, or the 485 EXP board) or OpenRB-150.
 * Library: Dynamixel2Arduino (see docs/firmware.md for versions).
 *
 * The controller is the shared C core (modbot_wave.c, the same arithmetic as
 * modbot/control/wave.py); the robot comes from robot_params.h, written by
 * modbot.firmware.writer.write_firmware together with a copy of the core, because the
 * Arduino builder only compiles the files in this folder.
 *
 * Sequence, and why:
 *   1. CHECK  ping every expected ID and compare its model number: a robot wired or
 *             numbered differently from the evolved one must not move at all.
 *   2. WAIT   MODBOT_START_DELAY_MS with the LED blinking: time to put the robot down.
 *   3. RAMP   read where each servo is, torque on, move along a half-cosine to the
 *             t = 0 pose in MODBOT_RAMP_S: no jump at the start.
 *   4. PLAY   the clamped wave controller at MODBOT_CONTROL_RATE_HZ for MODBOT_DURATION_S.
 *   5. torque off on every servo: at the end, on a bus fault, on the stop button and on
 *      a stop byte on USB serial ('s', 'x', space, ESC or Ctrl-C). Send 'g' to play again.
 */
#include <Dynamixel2Arduino.h>

#include "modbot_wave.h"
#include "robot_params.h"

#if MODBOT_PARAMS_SCHEMA != 1
#error "robot_params.h was generated for another version of modbot_player; regenerate it"
#endif

/* ---- board wiring (override with -D or edit here) --------------------------------- */
#if defined(ARDUINO_OpenCM904)
  #ifdef MODBOT_USE_485_EXP
    #define DXL_SERIAL Serial3          /* OpenCM 485 EXP board's DXL ports */
    #define MODBOT_DIR_PIN 22
  #else
    #define DXL_SERIAL Serial1          /* the OpenCM9.04's own 3-pin TTL ports */
    #define MODBOT_DIR_PIN 28
  #endif
  #define USB_SERIAL Serial
  #ifndef MODBOT_STOP_PIN
    #define MODBOT_STOP_PIN BOARD_BUTTON_PIN /* the user button, reads HIGH when pressed */
    #define MODBOT_STOP_ACTIVE HIGH
  #endif
#elif defined(ARDUINO_OpenRB)
  #define DXL_SERIAL Serial1            /* OpenRB-150 switches direction in hardware */
  #define MODBOT_DIR_PIN -1
  #define USB_SERIAL Serial
#else
  #define DXL_SERIAL Serial1            /* e.g. a DYNAMIXEL Shield */
  #define MODBOT_DIR_PIN 2
  #define USB_SERIAL Serial
#endif

#ifndef LED_BUILTIN
  #define LED_BUILTIN BOARD_LED_PIN
#endif
#ifndef MODBOT_STOP_PIN
  #define MODBOT_STOP_PIN -1            /* no stop button: use USB serial or the power switch */
#endif
#ifndef MODBOT_STOP_ACTIVE
  #define MODBOT_STOP_ACTIVE LOW        /* a button to GND with the internal pull-up */
#endif
#ifndef MODBOT_START_DELAY_MS
  #define MODBOT_START_DELAY_MS 5000UL
#endif
#ifndef MODBOT_MAX_MISSES
  #define MODBOT_MAX_MISSES 3           /* consecutive failed writes to one servo = fault */
#endif

/* Status-packet error bits that mean the servo protects itself: stop the robot.
 * Protocol 1.0: overload 0x20, overheating 0x04, input voltage 0x01.
 * Protocol 2.0: bit 0x80 is the hardware-alert flag. */
#if MODBOT_PROTOCOL_MAJOR == 1
  #define MODBOT_FATAL_STATUS 0x25
#else
  #define MODBOT_FATAL_STATUS 0x80
#endif

using namespace ControlTableItem;

Dynamixel2Arduino dxl(DXL_SERIAL, MODBOT_DIR_PIN);

enum PlayerState { ST_CHECK, ST_WAIT, ST_RAMP, ST_PLAY, ST_DONE, ST_FAULT };
static PlayerState state = ST_CHECK;
static uint8_t misses[MODBOT_N_JOINTS];
static double ramp_from[MODBOT_N_JOINTS];
static double ramp_to[MODBOT_N_JOINTS];
static uint32_t phase_start_us = 0;
static uint32_t next_tick_us = 0;
static uint32_t wait_start_ms = 0;
static uint32_t overruns = 0;

static void say(const char *text) { USB_SERIAL.println(text); }

static void say_id(const char *text, uint8_t id)
{
  USB_SERIAL.print(text);
  USB_SERIAL.println(id);
}

/* Torque off on every servo, several tries each: the one thing that must always happen. */
static void release_all(void)
{
  for (int k = 0; k < MODBOT_N_JOINTS; k++) {
    for (int attempt = 0; attempt < 3; attempt++) {
      if (dxl.torqueOff(MODBOT_JOINTS[k].servo_id)) break;
    }
  }
}

static void fault(const char *why, uint8_t id)
{
  release_all();
  USB_SERIAL.print("FAULT: ");
  USB_SERIAL.print(why);
  USB_SERIAL.print(" (servo ");
  USB_SERIAL.print(id);
  USB_SERIAL.println("); torque released. Fix it, then send 'g'.");
  state = ST_FAULT;
}

static bool stop_requested(void)
{
  bool stop = false;
  while (USB_SERIAL.available() > 0) {
    int c = USB_SERIAL.read();
    if (c == 's' || c == 'S' || c == 'x' || c == 'X' || c == ' ' || c == 27 || c == 3) stop = true;
    if (c == 'g' || c == 'G') {
      if (state == ST_DONE || state == ST_FAULT) state = ST_CHECK;
    }
  }
#if MODBOT_STOP_PIN >= 0
  if (digitalRead(MODBOT_STOP_PIN) == MODBOT_STOP_ACTIVE) stop = true;
#endif
  return stop;
}

/* Every expected ID answers with the expected model, and is in position (joint) mode. */
static bool check_bus(void)
{
  bool ok = true;
  for (int k = 0; k < MODBOT_N_JOINTS; k++) {
    uint8_t id = MODBOT_JOINTS[k].servo_id;
    if (!dxl.ping(id)) {
      say_id("missing: no answer from servo ", id);
      ok = false;
      continue;
    }
    uint16_t model = dxl.getModelNumber(id);
    if (model != MODBOT_SERVO_MODEL_NUMBER) {
      USB_SERIAL.print("wrong model: servo ");
      USB_SERIAL.print(id);
      USB_SERIAL.print(" is model ");
      USB_SERIAL.print(model);
      USB_SERIAL.print(", expected " MODBOT_SERVO_MODEL_NAME " (");
      USB_SERIAL.print(MODBOT_SERVO_MODEL_NUMBER);
      USB_SERIAL.println(")");
      ok = false;
      continue;
    }
    dxl.torqueOff(id);
#if MODBOT_FAMILY_IS_AX
    /* CW and CCW angle limits both 0 is wheel mode: goal positions would be ignored. Not
     * rewritten here on purpose (EEPROM): set it once with `modbot` or Dynamixel Wizard. */
    if (dxl.readControlTableItem(CW_ANGLE_LIMIT, id) == 0 &&
        dxl.readControlTableItem(CCW_ANGLE_LIMIT, id) == 0) {
      say_id("servo is in wheel mode (angle limits 0/0), set joint mode: ", id);
      ok = false;
    }
#else
    if (dxl.readControlTableItem(OPERATING_MODE, id) != OP_POSITION) {
      if (!dxl.setOperatingMode(id, OP_POSITION)) {
        say_id("cannot set position mode on servo ", id);
        ok = false;
      }
    }
#endif
  }
  return ok;
}

static bool write_goal(int k, double joint_rad)
{
  const modbot_joint *j = &MODBOT_JOINTS[k];
  int32_t ticks = modbot_joint_ticks(j, MODBOT_SERVO_FAMILY, joint_rad);
  bool ok = dxl.setGoalPosition(j->servo_id, (float)ticks, UNIT_RAW);
  if (ok && (dxl.getLastStatusPacketError() & MODBOT_FATAL_STATUS)) {
    fault("servo reports overload, overheating or voltage error", j->servo_id);
    return false;
  }
  if (!ok) {
    if (++misses[k] >= MODBOT_MAX_MISSES) {
      fault("servo stopped answering", j->servo_id);
      return false;
    }
  } else {
    misses[k] = 0;
  }
  return true;
}

static bool start_ramp(void)
{
  for (int k = 0; k < MODBOT_N_JOINTS; k++) {
    const modbot_joint *j = &MODBOT_JOINTS[k];
    int32_t present = dxl.readControlTableItem(PRESENT_POSITION, j->servo_id);
    if (dxl.getLastLibErrCode() != 0) {
      fault("cannot read present position", j->servo_id);
      return false;
    }
    double here = modbot_ticks_to_rad(MODBOT_SERVO_FAMILY, j->direction, j->zero_offset, present);
    ramp_from[k] = modbot_clamp(here, j->joint_min, j->joint_max);
    ramp_to[k] = modbot_wave_setpoint(j, 0.0);
    misses[k] = 0;
  }
  /* Hold the present position first so that torque-on never makes a servo jump. */
  for (int k = 0; k < MODBOT_N_JOINTS; k++) {
    if (!write_goal(k, ramp_from[k])) return false;
    if (!dxl.torqueOn(MODBOT_JOINTS[k].servo_id)) {
      fault("cannot enable torque", MODBOT_JOINTS[k].servo_id);
      return false;
    }
  }
  return true;
}

void setup()
{
  USB_SERIAL.begin(115200);              /* never wait for a host: the robot is untethered */
#if MODBOT_STOP_PIN >= 0
  pinMode(MODBOT_STOP_PIN, MODBOT_STOP_ACTIVE == LOW ? INPUT_PULLUP : INPUT);
#endif
  pinMode(LED_BUILTIN, OUTPUT);
  dxl.begin(MODBOT_BAUD);
  dxl.setPortProtocolVersion(MODBOT_PROTOCOL_VERSION);
  release_all();
}

void loop()
{
  bool stop = stop_requested();
  uint32_t now_us = micros();

  switch (state) {
  case ST_CHECK:
    say("modbot_player: checking the bus against robot_params.h (" MODBOT_SERVO_MODEL_NAME ")");
    if (check_bus()) {
      say("bus OK; starting soon. Send 's' or press the stop button to abort.");
      wait_start_ms = millis();
      state = ST_WAIT;
    } else {
      release_all();
      say("bus does not match the robot: nothing will move. Send 'g' to check again.");
      state = ST_FAULT;
    }
    break;

  case ST_WAIT:
    digitalWrite(LED_BUILTIN, ((millis() / 250) & 1) ? HIGH : LOW);
    if (stop) {
      say("stopped before start");
      state = ST_DONE;
    } else if (millis() - wait_start_ms >= MODBOT_START_DELAY_MS) {
      if (start_ramp()) {
        say("ramping to the start pose");
        phase_start_us = micros();
        next_tick_us = phase_start_us;
        state = ST_RAMP;
      }
    }
    break;

  case ST_RAMP:
  case ST_PLAY:
    if (stop) {
      release_all();
      say("stopped: torque released");
      state = ST_DONE;
      break;
    }
    if ((int32_t)(now_us - next_tick_us) < 0) break;  /* not yet time for the next cycle */
    {
      double t = (double)(uint32_t)(now_us - phase_start_us) * 1e-6;
      if (state == ST_RAMP) {
        for (int k = 0; k < MODBOT_N_JOINTS && state == ST_RAMP; k++) {
          write_goal(k, modbot_ramp(ramp_from[k], ramp_to[k], t, MODBOT_RAMP_S));
        }
        if (state == ST_RAMP && t >= MODBOT_RAMP_S) {
          say("playing");
          phase_start_us = now_us;  /* the controller's t = 0 */
          next_tick_us = now_us;
          overruns = 0;
          state = ST_PLAY;
          break;
        }
      } else {
        if (t >= MODBOT_DURATION_S) {
          release_all();
          USB_SERIAL.print("done: torque released; late cycles: ");
          USB_SERIAL.println(overruns);
          state = ST_DONE;
          break;
        }
        for (int k = 0; k < MODBOT_N_JOINTS && state == ST_PLAY; k++) {
          write_goal(k, modbot_wave_setpoint(&MODBOT_JOINTS[k], t));
        }
      }
      /* Fixed-rate schedule; after a late cycle skip ahead rather than burst to catch up. */
      next_tick_us += MODBOT_CONTROL_PERIOD_US;
      if ((int32_t)(micros() - next_tick_us) > 0) {
        overruns++;
        next_tick_us = micros();
      }
    }
    break;

  case ST_DONE:
    digitalWrite(LED_BUILTIN, HIGH);
    break;

  case ST_FAULT:
    digitalWrite(LED_BUILTIN, ((millis() / 80) & 1) ? HIGH : LOW);
    break;
  }
}
