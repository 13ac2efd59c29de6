"""Device emulator of the kiwi robot: physics, sonar ray-casting and the firmware's protocol, in Python."""


def register() -> None:
    """Makes pyserial's serial_for_url() know the emu:// URL (sim_device/protocol_emu.py)."""
    import serial

    if "sim_device" not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append("sim_device")
