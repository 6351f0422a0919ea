#!/usr/bin/python3
"""Checks the numbers cocarry-model prints against values known independently of the code that computes them.

  check_model_cli.py COCARRY_MODEL jacobian|gravity

At the paper's q0 = [0,0,0,0, 0,44,0,101,0,-55,0] deg (wheels, then arm joints 1..7):
 jacobian: J (6 x 11, task frame) has the shape it documents; its flange linear z row over the arm joints is
   J_v^T e_z = (0, -0.640, 0.009, -0.348, 0, -0.1675, 0) Nm/N, the independent computation of
   /work/shared/experiment-notes.md (given to 3-4 decimals: each value within half its last digit); and every arm
   column equals the finite difference of the flange pose that `cocarry-model fk` prints (positions and rotation
   matrix, central differences with h = 1e-6 rad: truncation ~h^2 = 1e-12, rounding of the printed 17 digits
   ~1e-16 / h = 1e-10; limit 1e-7).
 gravity: tau_arm_only_Nm[joint 2] = -15.03 +- 0.01 Nm: the bare arm's own weight at q0, from the platform notes' two
   measurements (1 kg at the flange: tau2 = -21.31 Nm; 3 kg: -33.9 Nm, i.e. -6.29 Nm per kg = 9.81 * -0.641) minus
   the 1 kg at the flange, 9.81 * J_v^T e_z[2] = -6.278 Nm; and the payload's part, tau(p) - tau(0) for p = 1, 3 kg
   at the tool point, equals p * g * (z row of the tool point's Jacobian), the Jacobian taken by finite differences of
   the tool position `cocarry-model fk` prints (the motors hold the weight: tau = J^T (m g e_z); limit 1e-6 N m per
   kg, the finite difference's error times m g).
Exit status 0 when every check holds, 1 otherwise; every check is printed with its numbers."""
import json
import subprocess
import sys

import numpy as np

Q0_DEG = [0, 0, 0, 0, 0, 44, 0, 101, 0, -55, 0]
G = 9.81
failures = 0


def check(name, ok, detail):
    global failures
    print("%s %s: %s" % ("PASS" if ok else "FAIL", name, detail))
    failures += 0 if ok else 1


def model(exe, *args):
    out = subprocess.run([exe, *args], capture_output=True, text=True)
    if out.returncode != 0:
        print("FAIL: %s %s exited %d: %s" % (exe, " ".join(args), out.returncode, out.stderr.strip()))
        sys.exit(1)
    return json.loads(out.stdout)


def qarg(q_rad):
    return ",".join("%.17g" % v for v in q_rad)


def fk(exe, q_rad):
    return model(exe, "fk", "--q", qarg(q_rad))


def fd_jacobian(exe, q_rad, key, h=1e-6):
    """Central differences over the arm joints (inputs 4..10) of fk's KEY (a 3-vector or a 3x3 matrix)."""
    cols = []
    for i in range(4, 11):
        qp, qm = list(q_rad), list(q_rad)
        qp[i] += h
        qm[i] -= h
        a, b = np.asarray(fk(exe, qp)[key]), np.asarray(fk(exe, qm)[key])
        cols.append((a - b) / (2 * h))
    return cols


def main():
    exe, what = sys.argv[1], sys.argv[2]
    q0 = list(np.radians(Q0_DEG))
    if what == "jacobian":
        j = np.asarray(model(exe, "jacobian", "--q", qarg(q0))["J"], dtype=float)
        check("shape", j.shape == (6, 11), "J is %s (want 6 x 11)" % (j.shape,))
        if j.shape != (6, 11):
            return 1
        notes = np.array([0, -0.640, 0.009, -0.348, 0, -0.1675, 0])
        half_digit = np.array([5e-4, 5e-4, 5e-4, 5e-4, 5e-4, 5e-5, 5e-4])
        err = np.abs(j[2, 4:] - notes)
        check("J_v^T e_z at q0 (experiment notes)", bool(np.all(err <= half_digit)),
              "J[2, arm] = %s vs %s, worst error %.2e (limits: half the last digit given)" % (
                  np.array2string(j[2, 4:], precision=5), notes, err.max()))
        lin = np.array(fd_jacobian(exe, q0, "flange_position_m")).T  # 3 x 7
        rot = fd_jacobian(exe, q0, "flange_rotation")  # 7 of dR/dq
        r0 = np.asarray(fk(exe, q0)["flange_rotation"])
        ang = np.array([[(d @ r0.T)[2, 1], (d @ r0.T)[0, 2], (d @ r0.T)[1, 0]] for d in rot]).T  # omega = vee(dR R^T)
        e_lin = np.abs(j[0:3, 4:] - lin).max()
        e_ang = np.abs(j[3:6, 4:] - ang).max()
        check("J arm columns = finite differences of fk", e_lin <= 1e-7 and e_ang <= 1e-7,
              "largest difference linear %.2e m/rad, angular %.2e rad/rad (limit 1e-7)" % (e_lin, e_ang))
    elif what == "gravity":
        g0 = model(exe, "gravity", "--q", qarg(q0), "--payload", "0")
        arm_only = np.asarray(g0["tau_arm_only_Nm"], dtype=float)
        check("bare arm's own weight at joint 2 (platform notes)", abs(arm_only[1] - (-15.03)) <= 0.01,
              "tau_arm_only_Nm[2] = %.4f N m, expected -21.31 - 9.81 * (-0.640) = -15.03 +- 0.01" % arm_only[1])
        jz = np.array(fd_jacobian(exe, q0, "tool_position_m"))[:, 2]  # z row of the tool point's Jacobian
        t0 = np.asarray(g0["tau_Nm"], dtype=float)
        for p in (1.0, 3.0):
            tp = np.asarray(model(exe, "gravity", "--q", qarg(q0), "--payload", "%g" % p)["tau_Nm"], dtype=float)
            want = p * G * jz
            err = np.abs((tp - t0) - want).max()
            check("payload %g kg at the tool = m g J_tool^T e_z" % p, err <= 1e-6 * p,
                  "tau(%g) - tau(0) = %s vs %s N m, worst error %.2e (limit %.0e)" % (
                      p, np.array2string(tp - t0, precision=4), np.array2string(want, precision=4), err, 1e-6 * p))
        tp1 = np.asarray(model(exe, "gravity", "--q", qarg(q0), "--payload", "1")["tau_Nm"], dtype=float)
        check("sign: the motors hold the weight (joint 2 negative at q0)", tp1[1] < arm_only[1] < 0,
              "tau2 with tool and 1 kg %.3f, bare arm %.3f N m" % (tp1[1], arm_only[1]))
    else:
        print(__doc__)
        return 2
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
