"""cocotb benches of the Fuzzy-PI tops (``fuzzypi``, ``fuzzypi3``) against ``golden.fuzzypi``.

- :mod:`tb.fuzzypi.stimuli`: set-point / sensor streams (uniform, tracking steps, held errors);
- :mod:`tb.fuzzypi.cocotb_fuzzypi`: the cocotb tests of the one-joint top;
- :mod:`tb.fuzzypi.cocotb_channels`: the cocotb tests of a many-channel top (``fuzzypi
  --channels C``, the three joints of ``fuzzypi3``);
- ``tb/test_fuzzypi.py``: the pytest launcher (configurations, build, run).
"""
