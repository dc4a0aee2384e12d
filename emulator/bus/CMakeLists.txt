# emulator/bus: targets are added here as the layer is built.
