#!/usr/bin/env python3
"""Flat profile of a QEMU run: instructions executed per function (docs/cross.md).

    qemu-system-arm -M mps2-an385 -nographic -monitor none -serial null \
        -semihosting-config enable=on,target=native -icount shift=0 -kernel IMAGE.elf \
        -d in_asm,exec,nochain -D run.log
    tools/cross/qemu-flat-profile.py IMAGE.elf run.log [TOP]

Every executed translation block (an "exec" line, with chaining off so that none is
skipped) counts the instructions of its latest translation (the "in_asm" block before it),
attributed to the function symbol containing its start address (arm-none-eabi-nm). The log
of a whole fig7 replay is ~7 GB; the numbers are per run (divide by the 10324 cycles of the
two passes for per cycle; start-up and the frame output are included).
"""
import bisect
import collections
import re
import subprocess
import sys

RX_EXEC = re.compile(r'^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/')
RX_INSN = re.compile(r'^0x([0-9a-f]+):\s')


def symbols(elf):
    """(address, name) of the code symbols, sorted by address."""
    out = subprocess.run(['arm-none-eabi-nm', '-C', '-S', '--defined-only', elf],
                         capture_output=True, text=True, check=True).stdout
    syms = []
    for line in out.splitlines():
        p = line.split(' ', 3)
        if len(p) == 4 and p[2] in 'tTwW':
            syms.append((int(p[0], 16), p[3]))
    return sorted(syms)


def executed_blocks(log):
    """(start address, instructions) of every executed translation block, in order: an exec
    line counts its block's latest translation (the "in_asm" block before it). Shared with
    tools/cross/qemu-per-entry.py."""
    size = {}
    start, n = None, 0
    with open(log, errors='replace') as f:
        for line in f:
            if line.startswith('Trace'):
                if start is not None:
                    size[start] = n
                    start = None
                m = RX_EXEC.match(line)
                if m:
                    pc = int(m.group(1), 16)
                    yield pc, size.get(pc, 0)
            elif line.startswith('IN:'):
                if start is not None:
                    size[start] = n
                start, n = None, 0
            elif line.startswith('0x'):
                m = RX_INSN.match(line)
                if m:
                    if start is None:
                        start = int(m.group(1), 16)
                    n += 1


def block_counts(log):
    """Instructions executed per translation-block start address."""
    count = collections.Counter()
    for pc, n in executed_blocks(log):
        count[pc] += n
    return count


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit('usage: qemu-flat-profile.py IMAGE.elf QEMU.log [TOP]')
    syms = symbols(sys.argv[1])
    addrs = [a for a, _ in syms]
    per = collections.Counter()
    for pc, c in block_counts(sys.argv[2]).items():
        i = bisect.bisect_right(addrs, pc) - 1
        per[syms[i][1][:150] if i >= 0 else '?'] += c
    total = sum(per.values())
    print('total', total)
    for name, c in per.most_common(int(sys.argv[3]) if len(sys.argv) > 3 else 40):
        print('%10d %5.1f%% %s' % (c, 100.0 * c / max(total, 1), name))


if __name__ == '__main__':
    main()
