"""Median wall and CPU time of CLI commands, two binaries run alternately.

    python3 benches/cli_times.py BEFORE_BINARY AFTER_BINARY [RUNS]

CPU = user + system time of the child. Used for docs/benchmarks.md on a shared machine:
quote the ratios, re-measure absolute numbers on a quiet one.
"""
import subprocess, time, resource, statistics, sys
BEFORE, AFTER = sys.argv[1], sys.argv[2]
cmds = [
 ["tune","--all","--target-settle","2s"],
 ["tune","--all","--target-settle","2s","--form","pid"],
 ["step","--all"],
 ["report","--out","/tmp/pumpgrind-report-timing","--force"],
]
N=int(sys.argv[3]) if len(sys.argv)>3 else 9
res={}
for c in cmds:
    for b in [BEFORE,AFTER]:
        res[(b," ".join(c))]=([],[])
    for i in range(N):
        for b in [BEFORE,AFTER]:
            r0=resource.getrusage(resource.RUSAGE_CHILDREN)
            t0=time.perf_counter()
            subprocess.run([b]+c,stdout=subprocess.DEVNULL,stderr=subprocess.DEVNULL)
            t1=time.perf_counter()
            r1=resource.getrusage(resource.RUSAGE_CHILDREN)
            w,cpu=res[(b," ".join(c))]
            w.append((t1-t0)*1e3); cpu.append((r1.ru_utime-r0.ru_utime+r1.ru_stime-r0.ru_stime)*1e3)
for c in cmds:
    k=" ".join(c)
    wb,cb=res[(BEFORE,k)]; wn,cn=res[(AFTER,k)]
    print(f"{k:50s} wall {statistics.median(wb):8.1f} -> {statistics.median(wn):8.1f} ms ({statistics.median(wb)/statistics.median(wn):.2f}x)   cpu {statistics.median(cb):8.1f} -> {statistics.median(cn):8.1f} ms ({statistics.median(cb)/statistics.median(cn):.2f}x)")
