"""cocotb testbenches of the generated tops, their pytest launchers, the differential fuzzing
and the simulation benchmark (see ``tb/README.md``)."""

__all__: list = []
