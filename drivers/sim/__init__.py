"""drivers.sim: the simulated UR controller (``framekin sim``) that ur_rtde's control, receive, IO
and dashboard clients drive unchanged: the servers (:mod:`drivers.sim.simulator`), the controller's
clock and motions (``controller``, ``motion``), the dashboard, the script interpreter
(``urscript``), the ports and the start-up helpers.
"""
