#!/usr/bin/env python3
"""Exact instructions between the entries of one function in a QEMU run (docs/cross.md "q9fast").

    qemu-system-arm -M mps2-an386 -nographic -monitor none -serial null \
        -semihosting-config enable=on,target=native -icount shift=0,sleep=off -kernel IMAGE.elf \
        -d in_asm,exec,nochain -D run.log          # or a fifo: mkfifo run.log first
    tools/cross/qemu-per-entry.py IMAGE.elf run.log OUT.txt [SYMBOL]

Writes one line per entry of SYMBOL (default PendSV_Handler: one line per cycle of the
target image): the instructions executed from that entry to the next one (everything the
core ran meanwhile: the cycle, its output after the measured part, SysTick, the idle loop).
Line 1 is what ran before the first entry. Unlike the image's SysTick stamps (40
instructions a count), the counts are exact, so two builds can be compared cycle by cycle.
Counting as tools/cross/qemu-flat-profile.py: an exec line counts its block's latest
translation.
"""
import importlib.util
import os
import subprocess
import sys

# The log parser of qemu-flat-profile.py (a file name with dashes: loaded by path).
_spec = importlib.util.spec_from_file_location(
    'qemu_flat_profile', os.path.join(os.path.dirname(os.path.abspath(__file__)), 'qemu-flat-profile.py'))
_profile = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_profile)


def entry_address(elf, symbol):
    out = subprocess.run(['arm-none-eabi-nm', '--defined-only', elf], capture_output=True, text=True,
                         check=True).stdout
    for line in out.splitlines():
        p = line.split()
        if len(p) == 3 and p[2] == symbol:
            return int(p[0], 16) & ~1
    sys.exit('qemu-per-entry: no symbol %s in %s' % (symbol, elf))


def per_entry(log, entry):
    totals = []
    current = 0
    for pc, n in _profile.executed_blocks(log):
        if pc == entry:
            totals.append(current)
            current = 0
        current += n
    totals.append(current)
    return totals


def main():
    if len(sys.argv) not in (4, 5):
        sys.exit('usage: qemu-per-entry.py IMAGE.elf QEMU.log OUT.txt [SYMBOL]')
    entry = entry_address(sys.argv[1], sys.argv[4] if len(sys.argv) > 4 else 'PendSV_Handler')
    totals = per_entry(sys.argv[2], entry)
    with open(sys.argv[3], 'w') as out:
        out.write(''.join('%d\n' % t for t in totals))


if __name__ == '__main__':
    main()
