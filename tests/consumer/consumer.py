"""The installed Python package trms, imported from the install prefix alone
(run_consumer_test.cmake): one controller step at the hover of the nominal model.
Usage: consumer.py PREFIX CONTROLLER.yaml"""
import sys

import trms

prefix, controller = sys.argv[1], sys.argv[2]
assert trms.__file__.startswith(prefix), f"trms imported from {trms.__file__}, not {prefix}"
model = trms.nominal_params()
c = trms.Controller(model=model, controller=controller)
u = c.step(0.0, trms.equilibrium(model)["x"], (0.0, 0.0))
assert u.shape == (2,) and all(lo <= v <= hi for v, lo, hi in zip(u, c.info["u_min"], c.info["u_max"]))
print(f"consumer.py: trms from {trms.__file__}: u = {u}")
