#!/usr/bin/env python3
"""Writes the project's own test motions as BVH files, next to this script.

They are motions the tracker was not tuned on, made to be hard where the CMU walking clips are
easy: a fast turn on the spot, a deep crouch, side steps with the legs crossing, and arm swings
with kicks. The skeleton is not CMU's: Mixamo-style joint names, centimetres, a 1.70 m adult,
ZXY rotation channels, 30 frames/s. Run it again after changing it (python3 make_motions.py);
the files are committed so that the benchmarks need no Python.
"""
import math
import os

FPS = 30

# name, parent, offset (cm); the root first, children after their parents.
JOINTS = [
    ("Hips", None, (0, 92, 0)),
    ("Spine", "Hips", (0, 9, 0)),
    ("Spine1", "Spine", (0, 14, 0)),
    ("Neck", "Spine1", (0, 24, 0)),
    ("Head", "Neck", (0, 9, 0)),
    ("LeftShoulder", "Spine1", (5, 19, 0)),
    ("LeftArm", "LeftShoulder", (12, 0, 0)),
    ("LeftForeArm", "LeftArm", (27, 0, 0)),
    ("LeftHand", "LeftForeArm", (25, 0, 0)),
    ("RightShoulder", "Spine1", (-5, 19, 0)),
    ("RightArm", "RightShoulder", (-12, 0, 0)),
    ("RightForeArm", "RightArm", (-27, 0, 0)),
    ("RightHand", "RightForeArm", (-25, 0, 0)),
    ("LeftUpLeg", "Hips", (9, -6, 0)),
    ("LeftLeg", "LeftUpLeg", (0, -41, 0)),
    ("LeftFoot", "LeftLeg", (0, -40, 0)),
    ("LeftToeBase", "LeftFoot", (0, -5, 11)),
    ("RightUpLeg", "Hips", (-9, -6, 0)),
    ("RightLeg", "RightUpLeg", (0, -41, 0)),
    ("RightFoot", "RightLeg", (0, -40, 0)),
    ("RightToeBase", "RightFoot", (0, -5, 11)),
]
END_SITES = {"Head": (0, 17, 0), "LeftHand": (9, 0, 0), "RightHand": (-9, 0, 0),
             "LeftToeBase": (0, 0, 6), "RightToeBase": (0, 0, 6)}


def rot(axis, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    if axis == "x":
        return [[1, 0, 0], [0, c, -s], [0, s, c]]
    if axis == "y":
        return [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mul(*ms):
    out = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    for m in ms:
        out = [[sum(out[i][k] * m[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return out


def euler_zxy(r):
    """Angles (z, x, y) in degrees with r = Rz(z) Rx(x) Ry(y)."""
    x = math.asin(max(-1.0, min(1.0, r[2][1])))
    z = math.atan2(-r[0][1], r[1][1])
    y = math.atan2(-r[2][0], r[2][2])
    return tuple(math.degrees(a) for a in (z, x, y))


def smooth(t):
    t = max(0.0, min(1.0, t))
    return t * t * (3 - 2 * t)


def ramp(t, t0, t1):
    return smooth((t - t0) / (t1 - t0))


# A pose: root position (cm) and a rotation matrix per joint (identity when absent). Limb angles
# follow one convention: thigh forward = flexion, knee bend = positive; arms down = 75 degrees
# below the horizontal rest (a T-pose) plus swings.
def leg(flex, knee, out=0.0, side=1):
    """Thigh and shin rotations: flexion forward (deg), knee bend (deg), out = abduction."""
    thigh = mul(rot("z", side * out), rot("x", -flex))
    return thigh, rot("x", knee)


def arm(down=75.0, forward=0.0, elbow=0.0, side=1):
    """Upper arm and forearm: `down` below the horizontal, `forward` swing, elbow bend."""
    upper = mul(rot("x", -forward), rot("z", -side * down))
    return upper, rot("y", -side * elbow)


def pose_base():
    return {"root": [0.0, 92.0, 0.0]}


def set_limbs(p, lf=0, lk=0, rf=0, rk=0, lo=0, ro=0, ld=75, lfw=0, le=10, rd=75, rfw=0, re=10):
    p["LeftUpLeg"], p["LeftLeg"] = leg(lf, lk, lo, 1)
    p["RightUpLeg"], p["RightLeg"] = leg(rf, rk, ro, -1)
    p["LeftArm"], p["LeftForeArm"] = arm(ld, lfw, le, 1)
    p["RightArm"], p["RightForeArm"] = arm(rd, rfw, re, -1)


def spin(t):
    """A fast turn on the spot: 360 degrees in 1.2 s with the arms out, then back 180 in 0.8 s."""
    p = pose_base()
    yaw = 360 * ramp(t, 1.0, 2.2) - 180 * ramp(t, 3.2, 4.0)
    out = 70 * (ramp(t, 0.6, 1.0) - ramp(t, 2.2, 2.8)) + 40 * (ramp(t, 3.0, 3.2) - ramp(t, 4.0, 4.5))
    step = math.sin(2 * math.pi * 2.5 * t) * 25 * (ramp(t, 0.9, 1.1) - ramp(t, 2.1, 2.3))
    set_limbs(p, lf=max(0, step), lk=max(0, 2 * step), rf=max(0, -step), rk=max(0, -2 * step),
              ld=75 - out, rd=75 - out, le=10 + out / 3, re=10 + out / 3)
    p["Hips"] = rot("y", yaw)
    p["Spine1"] = rot("y", 15 * math.sin(2 * math.pi * 0.7 * t))
    return p


def crouch(t):
    """Two deep crouches, a slow one and a fast one, the arms raised out to the sides."""
    d = ramp(t, 0.5, 1.7) - ramp(t, 2.3, 3.3) + ramp(t, 3.8, 4.3) - ramp(t, 4.6, 5.1)
    p = pose_base()
    hip, knee = 105 * d, 125 * d
    # Feet stay under the hips: the root goes down with the bent legs and back for balance.
    th, sh = 41, 40
    drop = th + sh - (th * math.cos(math.radians(hip)) + sh * math.cos(math.radians(knee - hip)))
    p["root"] = [0.0, 92.0 - drop, -th * math.sin(math.radians(hip)) + sh * math.sin(math.radians(knee - hip))]
    lean = 35 * d  # the trunk leans forward, and the legs with the pelvis
    set_limbs(p, lf=hip - lean, lk=knee, rf=hip - lean, rk=knee, lo=8 * d, ro=8 * d,
              ld=75 - 60 * d, rd=75 - 60 * d, lfw=80 * d, rfw=80 * d, le=20, re=20)
    p["Hips"] = rot("x", lean)
    p["LeftFoot"] = rot("x", -(knee - hip))  # flat on the floor
    p["RightFoot"] = rot("x", -(knee - hip))
    p["Spine1"] = rot("x", 15 * d)
    return p


def cross_step(t):
    """Side steps to the left with the right leg crossing in front, then behind (a grapevine),
    and back to the right, about 0.8 m each way."""
    p = pose_base()
    phase = t * 1.6  # steps per second
    direction = 1 if t < 3.0 else -1
    k = phase * 2 * math.pi
    # The crossing leg (right going left) swings across the other one, in front then behind.
    cross = 22 * math.sin(k / 2) ** 2
    front = 20 * math.sin(k / 2)
    lift = 35 * max(0.0, math.sin(k))
    side = direction
    set_limbs(p,
              lf=max(0, -front * 0.3), lk=10 + lift * 0.3, lo=12 * math.sin(k) ** 2,
              rf=front, rk=15 + lift, ro=-cross,
              ld=70, rd=70, lfw=15 * math.sin(k), rfw=-15 * math.sin(k))
    if side < 0:  # mirrored: the left leg crosses
        p["LeftUpLeg"], p["LeftLeg"] = leg(front, 15 + lift, -cross, 1)
        p["RightUpLeg"], p["RightLeg"] = leg(max(0, -front * 0.3), 10 + lift * 0.3,
                                             12 * math.sin(k) ** 2, -1)
    x = 80 * (ramp(t, 0.0, 3.0) - ramp(t, 3.0, 6.0)) - 40
    p["root"] = [x, 92.0 - 2 * abs(math.sin(k)), 0.0]
    p["Hips"] = rot("y", -side * 12 * math.sin(k / 2))
    p["Spine1"] = rot("y", side * 10 * math.sin(k / 2))
    return p


def swing(t):
    """Arm windmills, front kicks to 80 degrees, and jumping jacks."""
    p = pose_base()
    if t < 2.0:  # windmill: the arms circle in opposite phase
        a = 2 * math.pi * 1.2 * t
        set_limbs(p, ld=75 - 90 * (1 + math.sin(a)), rd=75 - 90 * (1 - math.sin(a)),
                  lfw=60 * math.cos(a), rfw=-60 * math.cos(a), le=5, re=5)
    elif t < 4.0:  # kicks, left then right, fast
        u = (t - 2.0) * 1.5
        kl = 80 * max(0.0, math.sin(2 * math.pi * u)) if int(u) % 2 == 0 else 0
        kr = 80 * max(0.0, math.sin(2 * math.pi * u)) if int(u) % 2 == 1 else 0
        set_limbs(p, lf=kl, lk=20 * math.sin(math.radians(kl)), rf=kr,
                  rk=20 * math.sin(math.radians(kr)), ld=60, rd=60, lfw=-40 * kl / 80 + 30 * kr / 80,
                  rfw=-40 * kr / 80 + 30 * kl / 80)
        p["Hips"] = rot("x", -10 * (kl + kr) / 80)
    else:  # jumping jacks
        j = 0.5 - 0.5 * math.cos(2 * math.pi * 1.4 * (t - 4.0))
        set_limbs(p, lo=22 * j, ro=22 * j, ld=75 - 150 * j, rd=75 - 150 * j, le=10, re=10)
        p["root"] = [0.0, 92.0 + 8 * math.sin(math.pi * j) - 4 * j, 0.0]
    return p


MOTIONS = {"spin": (spin, 5.0), "crouch": (crouch, 6.0), "cross-step": (cross_step, 6.0),
           "swing": (swing, 6.0)}


def hierarchy():
    children = {}
    for name, parent, _ in JOINTS:
        children.setdefault(parent, []).append(name)
    offsets = {name: off for name, _, off in JOINTS}
    lines = ["HIERARCHY"]

    def write(name, depth):
        pad = "\t" * depth
        lines.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {' '.join(f'{v:.2f}' for v in offsets[name])}")
        if depth == 0:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
                         "Yrotation")
        else:
            lines.append(f"{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation")
        for c in children.get(name, []):
            write(c, depth + 1)
        if name in END_SITES:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{",
                      f"{pad}\t\tOFFSET {' '.join(f'{v:.2f}' for v in END_SITES[name])}",
                      f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    write(JOINTS[0][0], 0)
    return lines


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    for name, (fn, duration) in MOTIONS.items():
        frames = int(duration * FPS) + 1
        lines = hierarchy() + ["MOTION", f"Frames: {frames}", f"Frame Time: {1 / FPS:.7f}"]
        for f in range(frames):
            p = fn(f / FPS)
            # Position channels add to the root's OFFSET.
            values = [f"{v - o:.3f}" for v, o in zip(p["root"], JOINTS[0][2])]
            for joint, _, _ in JOINTS:
                values += [f"{v:.3f}" for v in euler_zxy(p.get(joint, rot("x", 0)))]
            lines.append(" ".join(values))
        with open(os.path.join(here, f"{name}.bvh"), "w") as out:
            out.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
