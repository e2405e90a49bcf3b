/* A minimal stand-in for the Dynamixel2Arduino library's API (ROBOTIS, Apache-2.0), used only
 * to compile-check the sketches in firmware/ with avr-g++ (tests/firmware/test_sketches_avr.py).
 *
 * Why a stand-in: the library is not packaged by Debian and the tests have no network. This
 * header declares, with the library's own names and signatures (Dynamixel2Arduino 0.7.x,
 * src/Dynamixel2Arduino.h, utility/master.h, utility/port_handler.h, actuator.h), exactly the
 * part of the API the sketches use, so a misspelt call, a wrong argument type or a missing
 * include in a sketch fails to compile. It has no definitions: the sketches are compiled, not
 * linked, and nothing here pretends to drive a bus. Add a declaration here (copied from the
 * library) when a sketch starts using another part of the API. */
#ifndef MODBOT_DYNAMIXEL2ARDUINO_STANDIN_H
#define MODBOT_DYNAMIXEL2ARDUINO_STANDIN_H

#include <Arduino.h>

#define DXL_BROADCAST_ID 0xFE

typedef enum DXLLibErrorCode {
  DXL_LIB_OK = 0,
  DXL_LIB_PROCEEDING,
  DXL_LIB_ERROR_NOT_SUPPORTED,
  DXL_LIB_ERROR_TIMEOUT,
} DXLLibErrorCode_t;

enum OperatingMode {
  OP_POSITION = 0,
  OP_EXTENDED_POSITION,
  OP_CURRENT_BASED_POSITION,
  OP_VELOCITY,
  OP_PWM,
  OP_CURRENT,
  UNKNOWN_OP
};

enum ParamUnit { UNIT_RAW = 0, UNIT_RATIO, UNIT_RPM, UNIT_RADIAN, UNIT_DEGREE, UNIT_MILLI_AMPERE };

namespace ControlTableItem {
enum ControlTableItemIndex {
  MODEL_NUMBER = 0,
  MODEL_INFORMATION,
  FIRMWARE_VERSION,
  PROTOCOL_VERSION,
  ID,
  SECONDARY_ID,
  BAUD_RATE,
  DRIVE_MODE,
  CONTROL_MODE,
  OPERATING_MODE,
  CW_ANGLE_LIMIT,
  CCW_ANGLE_LIMIT,
  TEMPERATURE_LIMIT,
  MIN_VOLTAGE_LIMIT,
  MAX_VOLTAGE_LIMIT,
  TORQUE_ENABLE,
  LED,
  GOAL_POSITION,
  MOVING_SPEED,
  TORQUE_LIMIT,
  PRESENT_POSITION,
  PRESENT_SPEED,
  PRESENT_LOAD,
  PRESENT_VOLTAGE,
  PRESENT_TEMPERATURE,
  MOVING,
  HARDWARE_ERROR_STATUS,
  LAST_DUMMY_ITEM = 0xFF
};
}  // namespace ControlTableItem

class DXLPortHandler {
 public:
  DXLPortHandler();
  virtual void begin() = 0;
  virtual void end() = 0;
  virtual int available(void) = 0;
  virtual int read() = 0;
  virtual size_t write(uint8_t) = 0;
  virtual size_t write(uint8_t *buf, size_t len) = 0;
  bool getOpenState();
  void setOpenState(bool);
};

namespace DYNAMIXEL {

class SerialPortHandler : public DXLPortHandler {
 public:
  SerialPortHandler(HardwareSerial &port, const int dir_pin = -1);
  virtual void begin() override;
  virtual void end() override;
  virtual int available(void) override;
  virtual int read() override;
  virtual size_t write(uint8_t) override;
  virtual size_t write(uint8_t *buf, size_t len) override;
  virtual void begin(unsigned long baud);
  virtual unsigned long getBaud() const;
};

class Master {
 public:
  bool setPortProtocolVersion(float version);
  float getPortProtocolVersion() const;
  uint8_t getLastStatusPacketError() const;
  DXLLibErrorCode_t getLastLibErrCode() const;
};

}  // namespace DYNAMIXEL

class Dynamixel2Arduino : public DYNAMIXEL::Master {
 public:
  Dynamixel2Arduino(HardwareSerial &port, int dir_pin = -1);
  void begin(unsigned long baud = 57600);
  unsigned long getPortBaud() const;
  bool scan();
  bool ping(uint8_t id = DXL_BROADCAST_ID);
  uint16_t getModelNumber(uint8_t id);
  bool setID(uint8_t id, uint8_t new_id);
  bool torqueOn(uint8_t id);
  bool torqueOff(uint8_t id);
  bool ledOn(uint8_t id);
  bool ledOff(uint8_t id);
  bool setOperatingMode(uint8_t id, uint8_t mode);
  bool setGoalPosition(uint8_t id, float value, uint8_t unit = UNIT_RAW);
  float getPresentPosition(uint8_t id, uint8_t unit = UNIT_RAW);
  int32_t readControlTableItem(uint8_t item_idx, uint8_t id, uint32_t timeout = 100);
  bool writeControlTableItem(uint8_t item_idx, uint8_t id, int32_t data, uint32_t timeout = 100);
};

#endif /* MODBOT_DYNAMIXEL2ARDUINO_STANDIN_H */
