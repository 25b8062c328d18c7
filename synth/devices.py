"""Resource capacities of the devices the reports compare against."""

from dataclasses import dataclass

__all__ = ["Device", "XC6VLX240T", "LFE5U_85F"]


@dataclass(frozen=True)
class Device:
    """Name and resource capacity of an FPGA.

    Parameters
    ----------
    name : str
        Part name as the vendor writes it.
    ff : int
        Flip-flops.
    lut : int
        LUTs (LUT6 for Virtex-6, LUT4 for ECP5).
    mult : int
        Hard multipliers (DSP48E1 slices, or MULT18X18D).
    """

    name: str
    ff: int
    lut: int
    mult: int

    def percent(self, *, ff=None, lut=None, mult=None):
        """Return the use of each resource in percent of the device (None where not given)."""
        def pct(used, total):
            return None if used is None else 100.0 * used / total
        return {"PNR": pct(ff, self.ff), "PNLUT": pct(lut, self.lut),
                "PNMULT": pct(mult, self.mult)}


#: Virtex-6 of the paper (Xilinx DS150): 301,440 flip-flops, 150,720 LUTs, 768 DSP48E1.
XC6VLX240T = Device(name="xc6vlx240t-1ff1156", ff=301440, lut=150720, mult=768)

#: Lattice ECP5 LFE5U-85F (84k LUT4 / FF, 156 MULT18X18D); capacities as nextpnr reports them are
#: taken from its report at run time, these are for reference.
LFE5U_85F = Device(name="LFE5U-85F-6BG381C", ff=83640, lut=83640, mult=156)
