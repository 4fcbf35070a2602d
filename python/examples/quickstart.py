import numpy as np
import impact_map as im

panda = im.Robot.panda()
q = [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]          # rad, at the impact
qdot_minus = [0.0, 0.5, 0.0, 0.3, 0.0, -0.3, 0.0]   # rad/s, just before it
p = panda.predict(q, qdot_minus, inertia="theta", mu=0.3)   # eqs (9)-(16)
print(p.outcome, p.friction_mode, np.degrees(p.qdot_plus).round(2))
sim = im.simulate("panda_type01")                   # Model A, eqs (1)-(6): arrays t, q, qdot, ...
a = im.analyze(sim["t"], sim["q"], qdot=sim["qdot"])  # Sec. IV: detector, fit, eq (17)
print(a["impact_time"], a["variants"][2], a["abs_error_deg_s"][2].round(2))
