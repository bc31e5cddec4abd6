"""The benchmark report (make bench): controller, MCU, plant and speed
sections."""
