#!/usr/bin/env python3
"""Where a firmware's instructions go under QEMU, per function and per instruction.

    qemu-system-arm $(cat firmware/stm32f405/qemu.args) -kernel ELF \
        -d in_asm,exec,nochain -D /tmp/exec.log > /dev/null
    scripts/qemu-profile.py /tmp/exec.log ELF [--after SYMBOL] [--before SYMBOL] \
        [--annotate SYMBOL] [--per N]

QEMU logs each translated block (`in_asm`) and each block it executes (`exec`; `nochain`
makes it log every one). Each execution counts the block's instructions at their addresses;
`nm` maps addresses to functions. `--after` counts only after the last block in a function
whose name contains SYMBOL (e.g. `redesign`, to skip the design), `--before` only up to the
first one after that (e.g. `__aeabi_ul2f`, where the replay's adversarial QPs start).
`--annotate` prints the disassembly (llvm-objdump) of the functions whose names contain
SYMBOL with each instruction's count divided by `--per` (the steps in the window, say).
"""
import argparse
import bisect
import collections
import re
import subprocess


def symbols(elf):
    out = subprocess.run(["nm", "-C", "-S", elf], capture_output=True, text=True).stdout
    table = []
    for line in out.splitlines():
        parts = line.split(None, 3)
        if len(parts) == 4 and parts[2] in "tTwW":
            table.append((int(parts[0], 16) & ~1, int(parts[1], 16), parts[3]))
    table.sort()
    return table


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("log")
    ap.add_argument("elf")
    ap.add_argument("--after")
    ap.add_argument("--before")
    ap.add_argument("--annotate")
    ap.add_argument("--per", type=float, default=1.0)
    ap.add_argument("--top", type=int, default=30)
    args = ap.parse_args()

    table = symbols(args.elf)
    starts = [s[0] for s in table]

    def name(addr):
        i = bisect.bisect_right(starts, addr) - 1
        return table[i][2] if i >= 0 and addr < table[i][0] + table[i][1] else "?"

    blocks, block, trace = {}, None, []
    executed = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")
    instruction = re.compile(r"^0x([0-9a-f]{8}):")
    with open(args.log, errors="replace") as log:
        for line in log:
            if line.startswith("IN:"):
                block = []
            elif block is not None and (m := instruction.match(line)):
                block.append(int(m.group(1), 16))
            elif line.startswith("Trace"):
                if block:
                    blocks[block[0]] = block
                block = None
                pc = int(executed.match(line).group(1), 16)
                trace.append(tuple(blocks.get(pc, ())))

    lo, hi = 0, len(trace)
    if args.after:
        lo = next((k + 1 for k in range(len(trace) - 1, -1, -1)
                   if trace[k] and args.after in name(trace[k][0])), 0)
    if args.before:
        hi = next((k for k in range(lo, len(trace))
                   if trace[k] and args.before in name(trace[k][0])), len(trace))
    counts = collections.Counter(a for b in trace[lo:hi] for a in b)
    per_function = collections.Counter()
    for addr, n in counts.items():
        per_function[name(addr)] += n
    total = sum(counts.values())
    print(f"{total} instructions in the window ({total / args.per:.0f} per --per)")
    for fn, n in per_function.most_common(args.top):
        print(f"{n / args.per:12.0f} {100 * n / total:5.1f} %  {fn[:120]}")

    if args.annotate:
        for start, size, fn in table:
            if args.annotate not in fn:
                continue
            print(f"## {fn}")
            dis = subprocess.run(
                ["llvm-objdump", "-d", "--no-show-raw-insn",
                 f"--start-address={start}", f"--stop-address={start + size}", args.elf],
                capture_output=True, text=True).stdout
            for line in dis.splitlines():
                if m := re.match(r"\s*([0-9a-f]+):", line):
                    print(f"{counts.get(int(m.group(1), 16), 0) / args.per:9.0f} {line}")


if __name__ == "__main__":
    main()
