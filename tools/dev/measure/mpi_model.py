#!/usr/bin/python3
"""mpi_model.py - the scaling model of docs/scaling.md: predicted wall time and efficiency of a
distributed render or reference on N nodes from measured single-node figures and the
interconnect's latency and bandwidth.

usage: mpi_model.py [--work S] [--items N] [--item-bytes B] [--t-max S] [--min-chunk M]
                    [--cores C] [--launch S] [--launch-per-doubling S] [--setup S] [--write S]
                    [--latency S] [--bandwidth B/s] [--poll S] [--nodes 1,8,16,32,64]

  T(N) = T_launch(N) + T_setup + W / P + m t_max + (K / N) RTT + T_gather(N) + T_write
    P = N C workers, W = the loop's CPU seconds (sum of the items' costs),
    K = 2 P (1 + ln(n / (2 P m))) guided chunks (at least n / m when that is fewer),
    RTT = 2 L + poll, T_launch(N) = launch + per_doubling log2(N),
    T_gather(N) = (N - 1) L + S (N - 1) / (N B) + S / 5e9 (unpacking), S = n x item bytes
  E(N) = T(1) / (N T(N))
"""
import argparse
import math


def model(a, nodes):
    p = nodes * a.cores
    k = 2 * p * (1 + math.log(max(1.0, a.items / (2 * p * a.min_chunk))))
    k = min(k, a.items / a.min_chunk)
    rtt = 2 * a.latency + a.poll
    s = a.items * a.item_bytes
    launch = a.launch + a.launch_per_doubling * math.log2(nodes)
    gather = (nodes - 1) * a.latency + s * (nodes - 1) / (nodes * a.bandwidth) + s / 5e9
    compute = a.work / p + a.min_chunk * a.t_max + (k / nodes) * rtt * (nodes > 1)
    return {"launch": launch, "compute": compute, "gather": gather, "total": launch + a.setup + compute + gather + a.write}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", type=float, required=True, help="CPU seconds of the loop on one core")
    ap.add_argument("--items", type=float, required=True)
    ap.add_argument("--item-bytes", type=float, required=True)
    ap.add_argument("--t-max", type=float, required=True, help="the costliest item, seconds")
    ap.add_argument("--min-chunk", type=float, default=1)
    ap.add_argument("--cores", type=int, default=32)
    ap.add_argument("--launch", type=float, default=0.5)
    ap.add_argument("--launch-per-doubling", type=float, default=0.05)
    ap.add_argument("--setup", type=float, default=0.0)
    ap.add_argument("--write", type=float, default=0.0)
    ap.add_argument("--latency", type=float, default=2e-6)
    ap.add_argument("--bandwidth", type=float, default=12.5e9)
    ap.add_argument("--poll", type=float, default=2e-4)
    ap.add_argument("--nodes", default="1,8,16,32,64")
    a = ap.parse_args()
    nodes = [int(n) for n in a.nodes.split(",")]
    t1 = model(a, 1)["total"]
    print("| nodes | workers | launch s | compute s | gather s | total s | efficiency |")
    print("|---|---|---|---|---|---|---|")
    for n in nodes:
        m = model(a, n)
        print("| %d | %d | %.3f | %.3f | %.3f | %.3f | %.2f |" % (n, n * a.cores, m["launch"], m["compute"], m["gather"],
                                                                m["total"], t1 / (n * m["total"])))


if __name__ == "__main__":
    main()
