#!/usr/bin/env python3
"""A robot client in Python: posts a TUM RGB-D folder to a running `dikslam serve`, frame by frame.

    pip install requests
    python3 examples/robot_client.py DATASET_DIR [--url http://127.0.0.1:8080]

The folder holds rgb.txt and depth.txt (TUM lists: "stamp path" per line) and, optionally,
odometry.txt (TUM trajectory lines "stamp tx ty tz qx qy qz qw" of the wheel odometry).
Each RGB image is paired with the nearest depth image within 20 ms, as TUM's associate.py does.
"""
import argparse
import bisect
import json
import math
import os
import sys

import requests


def read_list(path):
    """(stamp, rest-of-line) pairs of a TUM list file, comments skipped."""
    out = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = line.split()
            out.append((float(parts[0]), parts[1:]))
    return out


def nearest(stamps, t, max_dt=0.02):
    i = bisect.bisect_left(stamps, t)
    best = None
    for j in (i - 1, i):
        if 0 <= j < len(stamps) and abs(stamps[j] - t) <= max_dt:
            if best is None or abs(stamps[j] - t) < abs(stamps[best] - t):
                best = j
    return best


def yaw(qx, qy, qz, qw):
    return math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    args = ap.parse_args()
    root = args.dataset
    rgb = read_list(os.path.join(root, "rgb.txt"))
    depth = read_list(os.path.join(root, "depth.txt"))
    depth_stamps = [s for s, _ in depth]
    odo_path = os.path.join(root, "odometry.txt")
    odo = read_list(odo_path) if os.path.exists(odo_path) else []
    odo_stamps = [s for s, _ in odo]

    r = requests.post(f"{args.url}/v1/sessions", json={"name": os.path.basename(root.rstrip("/"))})
    r.raise_for_status()
    session = r.json()["id"]
    print("session", session)

    for n, (t, (rgb_file,)) in enumerate(rgb):
        meta = {"stamp": t}
        k = nearest(odo_stamps, t)
        if k is not None:
            tx, ty, _tz, qx, qy, qz, qw = map(float, odo[k][1])
            meta["odometry"] = {"x": tx, "y": ty, "theta": yaw(qx, qy, qz, qw)}
        files = {
            "meta": (None, json.dumps(meta), "application/json"),
            "rgb": ("rgb.png", open(os.path.join(root, rgb_file), "rb"), "image/png"),
        }
        d = nearest(depth_stamps, t)
        if d is not None:
            files["depth"] = ("depth.png", open(os.path.join(root, depth[d][1][0]), "rb"), "image/png")
        r = requests.post(f"{args.url}/v1/sessions/{session}/frames", files=files)
        if r.status_code == 429:
            # The session's queue is full: wait as told and send the same frame again.
            import time
            time.sleep(float(r.headers.get("Retry-After", "1")))
            r = requests.post(f"{args.url}/v1/sessions/{session}/frames", files=files)
        if r.status_code != 200:
            problem = r.json()
            print(f"frame {n} refused: {problem['title']}: {problem['detail']} (field {problem.get('field')})",
                  file=sys.stderr)
            continue
        ack = r.json()
        if n % 50 == 0 or ack["events"]:
            p = ack["pose"]
            print(f"frame {ack['seq']:5d} t={t:.3f} pose ({p['x']:.3f}, {p['y']:.3f}, {p['theta']:.3f}) "
                  f"{ack['status']} {ack['events']}")

    r = requests.delete(f"{args.url}/v1/sessions/{session}", params={"save_map": "true"})
    print("closed:", r.status_code, r.json().get("map"))
    tum = requests.get(f"{args.url}/v1/sessions/{session}/trajectory", params={"format": "tum"}).text
    with open("trajectory.tum", "w") as f:
        f.write(tum)
    print("camera trajectory written to trajectory.tum")


if __name__ == "__main__":
    main()
