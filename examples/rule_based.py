"""The shipped rule-based controller as a plug-in: a starting point for your own.

phevsim's own supervisory controller is one implementation of the plug-in interface,
``phevsim.components.controller.control(veh, inp, out, mem)``: the loop calls it every step through the
same input and output records a plug-in gets. This file calls it as a plug-in, from its own memory, after
clearing the requests it was handed, so a run with it is the shipped controller's run exactly:

    phevsim run --controller examples/rule_based.py --cycle udds

To change one decision, copy this file and edit what ``control`` leaves in ``out`` after the call (or
replace the call). The engine's on/off and the gear stay the vehicle's mode logic and shift schedule
unless ``out.engine_on`` and ``out.gear`` are set (docs/controllers.md).
"""
from phevsim.components import controller


def control(veh, inp, out, mem):
    # the requests are the rule-based controller's own, not the ones handed in (rule_*)
    out.engine_torque_nm = 0.0
    out.motor_torque_nm = 0.0
    out.friction_brake_n = 0.0
    # its memory: the first controller.N_STATE values of mem (the regeneration window, the motor's
    # last available force); the mode and sport state come in as inp.mode and inp.sport
    controller.control(veh, inp, out, mem)
