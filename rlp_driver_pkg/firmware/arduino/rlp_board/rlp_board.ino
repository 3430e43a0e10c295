// RLP pan-tilt board: the portable firmware core (../../core) on an Arduino.
//
// Two hobby servos (pan, tilt) and a laser module; the serial protocol is in
// rlp_driver_pkg/PROTOCOL.md. Wiring and build notes: README.md beside this file.
#include <Arduino.h>
#include <Servo.h>

#include "src/core/rlp_board.h"     // C headers, extern "C" inside

// Pins (see README.md). Pins 9 and 10 are Timer1 PWM pins on an Uno/Nano.
static const uint8_t PAN_PIN = 9;
static const uint8_t TILT_PIN = 10;
static const uint8_t LASER_PIN = 7;        // drives the laser module's transistor/MOSFET gate
static const bool LASER_ACTIVE_HIGH = true;

// Hobby servo pulse: 1500 us at 0 rad, 500..2500 us over -90..+90 deg.
static const float US_PER_RAD = 1000.0f / 1.5707964f;
static const int PAN_CENTER_US = 1500;     // trim these to your mechanics
static const int TILT_CENTER_US = 1500;

static Servo servos[2];
static rlp_board board;

static void laser_pin(bool on)
{
    digitalWrite(LASER_PIN, (on == LASER_ACTIVE_HIGH) ? HIGH : LOW);
}

static void io_servo_write(void *, uint8_t joint, float position)
{
    if (joint > 1)
        return;
    int center = joint == 0 ? PAN_CENTER_US : TILT_CENTER_US;
    int us = center + (int)(position * US_PER_RAD);
    servos[joint].writeMicroseconds(constrain(us, 500, 2500));
}

static void io_laser_write(void *, int on)
{
    laser_pin(on != 0);
}

static void io_send(void *, const uint8_t *bytes, size_t len)
{
    // A frame is at most 66 bytes; the UART buffer takes it without blocking for long.
    Serial.write(bytes, len);
}

void setup()
{
    // Laser off before anything else: the pin floats until configured.
    pinMode(LASER_PIN, OUTPUT);
    laser_pin(false);

    servos[0].attach(PAN_PIN, 500, 2500);
    servos[1].attach(TILT_PIN, 500, 2500);
    Serial.begin(115200);

    rlp_board_config cfg;
    rlp_board_default_config(&cfg);
    rlp_board_io io;
    io.ctx = nullptr;
    io.servo_write = io_servo_write;
    io.laser_write = io_laser_write;
    io.read_joint = nullptr;               // hobby servos have no feedback: report the setpoint
    io.send = io_send;
    rlp_board_init(&board, &cfg, &io, millis());
}

void loop()
{
    uint8_t buf[32];
    int n = 0;
    while (Serial.available() > 0 && n < (int)sizeof buf)
        buf[n++] = (uint8_t)Serial.read();
    uint32_t now = millis();
    if (n > 0)
        rlp_board_receive(&board, buf, (size_t)n, now);
    rlp_board_tick(&board, now);
}
