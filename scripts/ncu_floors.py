#!/usr/bin/env python3
"""Per-kernel table from scripts/device_ncu's CSV (Nsight Compute raw page): launches, mean
time, DRAM bytes, FP32 flops (add + mul + 2 fma), and the floors they imply on an H100
(3.35 TB/s, 67 TFLOP/s FP32 non-tensor), sorted by total time. Usage: ncu_floors.py CSV"""
import collections, csv, re, sys

BW, FLOPS = 3.35e12, 67e12
lines = open(sys.argv[1]).read().splitlines()
start = next(i for i, l in enumerate(lines) if l.startswith('"ID"'))
rd = csv.reader(lines[start:])
hdr = next(rd)
next(rd)  # units
col = {h: i for i, h in enumerate(hdr)}
keys = ['gpu__time_duration.sum', 'dram__bytes_read.sum', 'dram__bytes_write.sum',
        'smsp__sass_thread_inst_executed_op_fadd_pred_on.sum',
        'smsp__sass_thread_inst_executed_op_fmul_pred_on.sum',
        'smsp__sass_thread_inst_executed_op_ffma_pred_on.sum',
        'sm__throughput.avg.pct_of_peak_sustained_elapsed',
        'gpu__compute_memory_throughput.avg.pct_of_peak_sustained_elapsed',
        'sm__warps_active.avg.pct_of_peak_sustained_active']
agg = collections.defaultdict(lambda: collections.defaultdict(float))
n = collections.Counter()


def num(x):
    try:
        return float(x.replace(',', ''))
    except ValueError:
        return 0.0


for r in rd:
    if len(r) < len(hdr):
        continue
    name = re.sub(r'\((anonymous namespace|<unnamed>)\)::|<unnamed>::', '', r[col['Kernel Name']])
    name = re.sub(r'^void ', '', name).split('(')[0]
    base = name.split('<')[0].split('::')[-1]
    # reduce_blocks and gather_kernel are templates with several uses: keep the argument
    name = base + ('<' + name.split('<', 1)[1].split(',')[0].split('::')[-1].rstrip('>') + '>'
                   if base in ('reduce_blocks', 'gather_kernel') else '')
    n[name] += 1
    for k in keys:
        agg[name][k] += num(r[col[k]])
total = sum(a['gpu__time_duration.sum'] for a in agg.values())
print('| kernel | launches | mean us | share | DRAM MB | FP32 GFLOP | floor us (bytes / 3.35 TB/s) '
      '| time / floor | SM % | memory % | warps active % |')
print('| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |')
for name, a in sorted(agg.items(), key=lambda kv: -kv[1]['gpu__time_duration.sum']):
    c = n[name]
    t = a['gpu__time_duration.sum'] / c * 1e-9
    b = (a['dram__bytes_read.sum'] + a['dram__bytes_write.sum']) / c
    f = (a[keys[3]] + a[keys[4]] + 2 * a[keys[5]]) / c
    floor = max(b / BW, f / FLOPS)
    print(f'| {name} | {c} | {t * 1e6:.1f} | {a["gpu__time_duration.sum"] / total:.3f} | '
          f'{b / 1e6:.1f} | {f / 1e9:.3f} | {floor * 1e6:.1f} | {t / floor if floor else 0:.1f} | '
          f'{a[keys[6]] / c:.0f} | {a[keys[7]] / c:.0f} | {a[keys[8]] / c:.0f} |')
