#!/usr/bin/env python3
"""Picks the fuzzing-run inputs worth committing to fuzz/corpus/<target>/, keeping it small: a
greedy cover of the features recorded in a libFuzzer merge control file, the existing seeds
counted first, at most N files in all. Prints the picked paths (not the seeds).

    build-fuzz/bin/fuzz_T -merge=1 -use_counters=0 -max_len=262144 \\
        -merge_control_file=/tmp/T.ctl /tmp/empty-dir fuzz/corpus/T build-fuzz/corpus/T
    python3 fuzz/pick_corpus.py /tmp/T.ctl fuzz/corpus/T 195 | xargs -I{} cp {} fuzz/corpus/T/
"""
import sys


def main(ctl, seed_dir, limit):
    lines = open(ctl).read().split("\n")
    count = int(lines[0])
    paths = lines[2:2 + count]
    features = {}
    for line in lines[2 + count:]:
        parts = line.split()
        if parts and parts[0] == "FT":
            features[int(parts[1])] = set(map(int, parts[2:]))
    seeds = [i for i, p in enumerate(paths) if p.startswith(seed_dir)]
    rest = [i for i, p in enumerate(paths) if not p.startswith(seed_dir)]
    covered = set().union(*(features.get(i, set()) for i in seeds))
    picked = []
    while rest and len(picked) + len(seeds) < limit:
        best = max(rest, key=lambda i: len(features.get(i, set()) - covered))
        gain = features.get(best, set()) - covered
        if not gain:
            break
        covered |= gain
        picked.append(best)
        rest.remove(best)
    total = set().union(*features.values()) if features else set()
    print(f"{len(covered)} of {len(total)} features with {len(seeds)} seeds and {len(picked)} "
          "picked inputs", file=sys.stderr)
    for i in picked:
        print(paths[i])


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
