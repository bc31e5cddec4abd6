"""Running sessions: one session over SocketCAN or in-process, the pools that
run many, and the VM that brings vcan to a host without CAN."""
