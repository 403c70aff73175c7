#!/usr/bin/env python3
"""Estimates the wall time of a clean build on N idle cores from a build_time.sh run.

Replays the build graph of DIR/build.ninja with each step's measured CPU time (DIR/steps.log,
written by cmake/time_step.sh) on N simulated cores, under two ordering rules:
  ninja  a step starts once its inputs exist (CMake's Ninja files let a target's compiles
         start before the libraries it links are archived);
  make   as CMake's Makefiles order it: a target's steps start only once every target it
         depends on is completely built.
The estimate is a lower bound for a real build (no I/O waits, archiving counted as free),
and unlike a wall time measured on a shared machine it does not depend on the others' load.

  scripts/build_schedule.py DIR [--cores N] [TARGET...]   (default: all)
"""
import argparse
import collections
import heapq
import os
import re


def read_edges(path):
    """build.ninja's build statements as (outputs, inputs) lists; phony edges included."""
    text = open(path).read().replace('$\n', ' ')
    edges = []
    for line in text.split('\n'):
        if not line.startswith('build '):
            continue
        line = line[len('build '):].replace('$ ', '\0').replace('$:', '\1')
        outs, rest = line.split(':', 1)
        outs = outs.replace('|', ' ').split()
        words = rest.split()
        rule, ins = words[0], [w for w in words[1:] if w not in ('|', '||', '|@')]
        fix = lambda w: w.replace('\0', ' ').replace('\1', ':')
        edges.append(([fix(o) for o in outs], [fix(i) for i in ins], rule))
    return edges


def read_cpu(path):
    """CPU seconds per step output (a step re-run after a fix replaces its failed try)."""
    cpu = {}
    for line in open(path):
        user, sys_, _, out = line.split(maxsplit=3)
        cpu[out.strip()] = float(user) + float(sys_)
    return cpu


ORDER = 'cmake_object_order_depends_target_'


def make_rules(edges):
    """Adds Make's target-level barriers: the order-only phony of target T, which lists the
    targets T depends on, now waits for those targets to be built, not just ordered."""
    result = []
    for outs, ins, rule in edges:
        if len(outs) == 1 and outs[0].startswith(ORDER):
            ins = ins + [i[len(ORDER):] for i in ins if i.startswith(ORDER)]
        result.append((outs, ins, rule))
    return result


def schedule(edges, cpu, cores, goals):
    """Wall time of a list schedule on `cores` cores of the edges the goals need."""
    producer = {}
    for k, (outs, _, _) in enumerate(edges):
        for o in outs:
            producer[o] = k
    needed, stack = set(), [producer[g] for g in goals]
    while stack:
        k = stack.pop()
        if k in needed:
            continue
        needed.add(k)
        stack.extend(producer[i] for i in edges[k][1] if i in producer)
    waiting = {k: {producer[i] for i in edges[k][1] if i in producer} for k in needed}
    users = collections.defaultdict(list)
    for k, deps in waiting.items():
        for d in deps:
            users[d].append(k)
    cost = {k: max((cpu.get(o, 0.0) for o in edges[k][0]), default=0.0) for k in needed}
    running, now, free, done = [], 0.0, cores, 0

    def finish(k):  # a step without cost (phony, archive) finishes as soon as it is ready
        nonlocal done
        done += 1
        for u in users[k]:
            waiting[u].discard(k)
            if not waiting[u]:
                finish(u) if cost[u] == 0.0 else ready.append(u)

    ready = collections.deque()
    for k in sorted(k for k, deps in waiting.items() if not deps):
        finish(k) if cost[k] == 0.0 else ready.append(k)
    while done < len(needed):
        while ready and free:
            free -= 1
            k = ready.popleft()
            heapq.heappush(running, (now + cost[k], k))
        if not running:
            raise SystemExit('build_schedule: the graph has steps that never become ready')
        now, k = heapq.heappop(running)
        free += 1
        finish(k)
    return now, sum(cost.values())


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('dir')
    parser.add_argument('targets', nargs='*', default=['all'])
    parser.add_argument('--cores', type=int, default=2)
    args = parser.parse_args()
    edges = read_edges(os.path.join(args.dir, 'build.ninja'))
    cpu = read_cpu(os.path.join(args.dir, 'steps.log'))
    missing = [t for t in args.targets if not any(t in outs for outs, _, _ in edges)]
    if missing:
        raise SystemExit(f'build_schedule: no such target in build.ninja: {" ".join(missing)}')
    ninja_wall, total = schedule(edges, cpu, args.cores, args.targets)
    make_wall, _ = schedule(make_rules(edges), cpu, args.cores, args.targets)
    print(f'{" ".join(args.targets)}: {total:.0f} CPU-s in the steps; on {args.cores} idle cores: '
          f'total / cores {total / args.cores:.0f} s, ninja order {ninja_wall:.0f} s, '
          f'make order {make_wall:.0f} s')


if __name__ == '__main__':
    main()
