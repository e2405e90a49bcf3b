/* bridge_config.h: default bus settings of modbot_bridge (AX-18A factory bus: 1 Mbps,
 * protocol 1.0). modbot.firmware.writer.write_firmware writes one for your robot. */
#ifndef MODBOT_BRIDGE_CONFIG_H
#define MODBOT_BRIDGE_CONFIG_H
#define MODBOT_BRIDGE_BAUD 1000000UL
#define MODBOT_BRIDGE_PROTOCOL 1.0
#endif
