#!/usr/bin/python3
"""STAND-IN for `percal render`, for testing the Slurm machinery only: it renders nothing.

Same command line and same on-disk behaviour as `percal render DESIGN --out SET --shard K/N
--workers W --threads T --resume`: it takes the design's pairs owed by shard K (pair i goes
to shard i mod N + 1), skips pairs already in SET/manifest.jsonl, and for each other pair
sleeps --seconds-per-pair (a stand-in for Blender's time), writes two small PGM images
whose bytes depend only on the pair id, then appends the pair to the manifest atomically
(whole manifest rewritten under a temporary name and renamed). A log goes to
SET/logs/stand_in_render.log, like the Blender logs of the real renderer.
"""
import argparse, hashlib, json, os, sys, time


def atomic_write(path, data):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.rename(tmp, path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("design")
    ap.add_argument("--out", required=True)
    ap.add_argument("--shard", default="1/1")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--seconds-per-pair", type=float, default=float(os.environ.get("STAND_IN_SECONDS_PER_PAIR", "1")))
    a = ap.parse_args()
    k, n = (int(x) for x in a.shard.split("/"))
    ids = [p["id"] for p in json.load(open(a.design))["pairs"]]  # a `percal design` file
    owed = [pid for i, pid in enumerate(ids) if i % n + 1 == k]
    os.makedirs(os.path.join(a.out, "images"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "logs"), exist_ok=True)
    log = open(os.path.join(a.out, "logs", "stand_in_render.log"), "a")
    manifest_path = os.path.join(a.out, "manifest.jsonl")
    lines = open(manifest_path).read().splitlines() if os.path.exists(manifest_path) else []
    if lines and not a.resume:
        sys.exit(f"stand-in render: {a.out} has finished pairs; pass --resume")
    done = {json.loads(l)["id"] for l in lines}
    print(f"stand-in render: shard {k}/{n}, {len(owed)} pairs owed, {len(done)} done, threads {a.threads}", file=log, flush=True)
    for pid in owed:
        if pid in done:
            continue
        print(f"stand-in render: rendering {pid}", file=log, flush=True)
        time.sleep(a.seconds_per_pair)
        images = {}
        for side in ("gt", "perturbed"):
            pixels = hashlib.sha256(f"{pid}/{side}".encode()).digest() * 6  # 12x16 bytes
            rel = f"images/{pid}_{side}.pgm"
            atomic_write(os.path.join(a.out, rel), b"P5 16 12 255\n" + pixels[:192])
            images[side] = rel
        lines.append(json.dumps({"id": pid, "kind": "trial", "experiment": "stand-in", "images": images}, sort_keys=True))
        atomic_write(manifest_path, ("\n".join(lines) + "\n").encode())
    print(f"stand-in render: shard {k}/{n} finished", file=log, flush=True)


if __name__ == "__main__":
    main()
