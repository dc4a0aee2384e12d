"""lss_emu: run lss-emu (an emulated bus of Lynxmotion Smart Servos) from Python tests.

    from lss_emu import Emulator
    with Emulator(servos="1-3", boot_delay=0.3) as emu:
        emu.wait_booted()
        assert emu.query("#1QID") == "*1QID1"
        emu.add_fault("drop_reply", servo=1)

Standard library and pyserial only. The pytest plugin (lss_emu.pytest_plugin, registered
through the pytest11 entry point) gives the fixtures `lss_emu` and `lss_emu_factory`.
"""

from .binary import BinaryNotFound, find_binary
from .control import ControlClient, ControlError, Fault
from .emulator import Emulator, EmulatorError, StartError, UnknownOption

__all__ = ["BinaryNotFound", "ControlClient", "ControlError", "Emulator", "EmulatorError", "Fault", "StartError",
           "UnknownOption", "find_binary"]
