"""Write docs/img/dataflow.svg: one MCB control tick, observation -> torque (docs/architecture.md).

    python scripts/architecture_figure.py
"""
from pathlib import Path

boxes = [  # (x, y, w, h, title, sub)
    (20, 40, 200, 64, "env.step (MuJoCo, 1 ms)", "mj_step2 + mj_step1; sensors"),
    (260, 40, 200, 64, "observation", "joint q, dq, tau; IMU; ankle F/T"),
    (500, 40, 220, 64, "ObservationGuard", "non-finite entries held / raised"),
    (500, 150, 220, 64, "StateObserver", "filters; BaseEstimator (5.2)"),
    (500, 260, 220, 64, "RobotModel.update (3.2)", "Pinocchio: M, C, g, CoM, J, Ad (3.18-3.23)"),
    (260, 200, 200, 64, "plan (PlanSource)", "setpoints (Table 6.2), contact plan"),
    (260, 370, 200, 64, "EndEffectors: tasks", "support / interaction / edge (wbc.tasks)"),
    (500, 370, 220, 64, "wrench cQP (6.108-6.112)", "wbc.qp: daqp / OSQP / quadprog"),
    (500, 480, 220, 64, "torque (wbc.nullspace)", "tau = -J'^T F + N tau_pose (6.17, 6.31)"),
    (260, 480, 200, 64, "action", "tau / tau_max in [-1, 1]"),
    (20, 480, 200, 64, "env (clip, count)", "info: wrenches, CoP, energy, diverged"),
]
arrows = [((220, 72), (260, 72)), ((460, 72), (500, 72)), ((610, 104), (610, 150)), ((610, 214), (610, 260)),
          ((610, 324), (610, 370)), ((500, 310), (450, 370)), ((360, 264), (360, 370)), ((460, 402), (500, 402)),
          ((610, 434), (610, 480)), ((500, 512), (460, 512)), ((260, 512), (220, 512)), ((120, 480), (120, 104))]
W, H = 740, 570
out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif">',
       '<title>wbc-bench: one MCB control tick, observation to torque</title>',
       '<defs><marker id="a" markerWidth="10" markerHeight="8" refX="9" refY="4" orient="auto">'
       '<path d="M0,0 L10,4 L0,8 z" fill="#444"/></marker></defs>',
       f'<rect width="{W}" height="{H}" fill="#fff"/>',
       '<text x="20" y="24" font-size="15" font-weight="bold">One control tick at 1 kHz (controllers/mcb.py composed of controllers/ parts and wbc_bench/wbc/)</text>']
for x, y, w, h, t, s in boxes:
    lib = t.startswith(("RobotModel", "EndEffectors", "wrench cQP", "torque"))
    out.append(f'<rect x="{x}" y="{y}" width="{w}" height="{h}" rx="6" fill="{"#e8f0fb" if lib else "#f4f4f4"}" stroke="#557"/>')
    out.append(f'<text x="{x + w / 2}" y="{y + 26}" font-size="13" text-anchor="middle" font-weight="bold">{t}</text>')
    out.append(f'<text x="{x + w / 2}" y="{y + 46}" font-size="11" text-anchor="middle" fill="#333">{s}</text>')
for (x1, y1), (x2, y2) in arrows:
    out.append(f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="#444" stroke-width="1.6" marker-end="url(#a)"/>')
out.append('<text x="30" y="300" font-size="11" fill="#555">next tick</text>')
out.append('<rect x="20" y="555" width="12" height="10" fill="#e8f0fb" stroke="#557"/>'
           '<text x="38" y="564" font-size="11">wbc_bench.wbc (library)</text>')
out.append("</svg>")
(Path(__file__).resolve().parents[1] / "docs" / "img" / "dataflow.svg").write_text("\n".join(out) + "\n")
