#!/usr/bin/python3
"""`fvpm bench` under mpirun (ctest mpi_bench_np2; docs/parallel.md, "Scaling"): Taylor-Green 100^2
oger on 2 ranks, 4 timed steps. Checks that rank 0 alone prints the distributed figures and that
they are sane:
- ghost fraction within 20 % of the geometric estimate of a slab decomposition: 2 ranks in the
  periodic L x L box cut the box into two slabs L x L/2; each rank receives the particles within W
  of its two edges (the cut and, through the period, the box's edge), 2 W L of area, against
  L^2/2 owned, so ghosts / owned = 2 W / (L / 2) = 4 W / L. The default halo (--halo auto: fvpm
  run's, the narrow one for Taylor-Green) is W = (1 + 0.25) 2R with R = 2h and h = 0.8 dx (the case
  default): 4.0 dx, L = 100 dx: 0.160 (the lattice: floor(W/dx) = 4 rows per edge, 0.160); the
  summary names the narrow halo and 0 < mean <= max for its A_ji and xdot + gradient exchanges,
  whose sum is at most the halo time.
- the load imbalance of the even split of an unperturbed lattice is 0 (at most 1e-3);
- owned per rank = N / 2; particle-steps/s = N / (s/step);
- 0 < mean <= max for the compute and halo times, 0 <= mean <= max for the rebuilds; the wall time
  per step is at least the busiest rank's compute time and at least the mean compute + halo +
  rebuild time (they are parts of it);
and that the serial bench keeps its table (header columns); `fvpm bench --ranks 2 --halo wide` (1
step) has the wide halo, W = (3 + 0.25) 2R = 10.4 dx: within 20 % of 0.416 (the lattice: 0.400);
`fvpm bench --ranks 2 --halo 2` starts
itself under mpirun (100^2, 1 step; skipped on one core, where mpirun would refuse 2 slots without
--oversubscribe) with the halo of 2 neighbour radii + skin (7.2 dx): ghost fraction within 20 % of
4 x 7.2 / 100 = 0.288, and `--ranks 3` under `mpirun -np 2` is refused (exit 2, one
message).
Usage: test_mpi_bench.py MPIEXEC [MPIEXEC_PREFLAGS...]; FVPM_BINARY from the environment."""
import os
import re
import subprocess
import sys

BINARY = os.environ["FVPM_BINARY"]
NX = 100
HALO_WIDTH_DX = (1 + 0.25) * 2 * (2 * 0.8)  # Solver::halo_width(HaloMode::narrow) in dx at h = 0.8 dx
SLAB_ESTIMATE = 4 * HALO_WIDTH_DX / NX


def number(pattern, text):
    m = re.search(pattern, text)
    if not m:
        raise AssertionError(f"no match for {pattern!r} in\n{text}")
    return [float(g) for g in m.groups()]


def main():
    mpiexec = sys.argv[1:]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [mpiexec[0], "-np", "2", "--oversubscribe", *mpiexec[1:], BINARY, "bench", "--sizes", str(NX), "--steps", "4",
           "--correction", "oger"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)
    out = p.stdout
    print(out + p.stderr)
    failures = []
    if p.returncode != 0:
        sys.exit(f"mpirun bench: exit {p.returncode}")
    if out.count("Taylor-Green benchmark on 2 MPI ranks") != 1 or out.count(f"nx {NX}:") != 1:
        failures.append("expected one header and one size block, from rank 0 only")
    N, R, sps, psps = number(r"nx \d+: (\d+) particles on (\d+) ranks x \d+ threads: (\S+) s/step, (\S+) particle-steps/s", out)
    own_mean, own_max, imb = number(r"owned per rank: mean (\S+), max (\S+); load imbalance (\S+)", out)
    gf_mean, gf_max = number(r"ghost fraction \(ghosts / owned\): mean (\S+), max (\S+)", out)
    cpu_max, cpu_mean = number(r"compute s/step: max (\S+), mean (\S+)", out)
    halo_max, halo_mean = number(r"halo exchange s/step: max (\S+), mean (\S+)", out)
    reb_max, reb_mean = number(r"rebuild s/step: max (\S+), mean (\S+)", out)
    a_max, a_mean, tr_max, tr_mean = number(r"of which A_ji exchange s/step: max (\S+), mean (\S+); "
                                            r"xdot \+ gradients: max (\S+), mean (\S+)", out)
    checks = [
        (N == NX * NX and R == 2, f"{N:.0f} particles on {R:.0f} ranks"),
        (abs(psps * sps / N - 1) < 1e-3, f"particle-steps/s {psps} != N / (s/step) = {N / sps}"),
        (own_mean == N / 2 and own_max == N / 2, f"owned mean {own_mean}, max {own_max}, expected {N / 2}"),
        (0 <= imb <= 1e-3, f"load imbalance {imb}"),
        (abs(gf_mean / SLAB_ESTIMATE - 1) <= 0.2, f"ghost fraction {gf_mean} not within 20 % of {SLAB_ESTIMATE:.3f}"),
        (gf_mean <= gf_max <= gf_mean * 1.2, f"ghost fraction max {gf_max}, mean {gf_mean}"),
        (0 < cpu_mean <= cpu_max, f"compute mean {cpu_mean}, max {cpu_max}"),
        (0 < halo_mean <= halo_max, f"halo mean {halo_mean}, max {halo_max}"),
        (0 <= reb_mean <= reb_max, f"rebuild mean {reb_mean}, max {reb_max}"),
        ("(narrow halo)" in out, "the default halo of Taylor-Green is not the narrow one"),
        (0 < a_mean <= a_max and 0 < tr_mean <= tr_max, f"A_ji {a_mean}/{a_max}, transport {tr_mean}/{tr_max}"),
        (a_mean + tr_mean <= halo_mean * (1 + 1e-3), f"the narrow exchanges {a_mean} + {tr_mean} exceed {halo_mean}"),
        (sps >= cpu_max * (1 - 1e-3), f"s/step {sps} below the busiest rank's compute {cpu_max}"),
        (sps >= (cpu_mean + halo_mean + reb_mean) * (1 - 1e-3), f"s/step {sps} below compute + halo + rebuild"),
    ]
    failures += [msg for ok, msg in checks if not ok]
    # The serial bench is unchanged: its table header.
    p = subprocess.run([BINARY, "bench", "--sizes", "20", "--steps", "1"], capture_output=True, text=True, timeout=60,
                       env=env)
    if p.returncode != 0 or not re.search(r"nx\s+particles\s+s/step\s+p-steps/s\s+geometry\s+fluxes\s+correction\s+kB/particle",
                                          p.stdout):
        failures.append(f"serial bench: exit {p.returncode}\n{p.stdout}{p.stderr}")
    for halo, rings, tag in (("2", 2, "(wide halo)"), ("wide", 3, "(wide halo)")):
        if (os.cpu_count() or 1) < 2:
            break
        p = subprocess.run([BINARY, "bench", "--ranks", "2", "--halo", halo, "--sizes", str(NX), "--steps", "1"],
                           capture_output=True, text=True, timeout=60, env=env)
        expect = 4 * (rings + 0.25) * 2 * (2 * 0.8) / NX
        try:
            if p.returncode != 0 or f"nx {NX}: {NX * NX} particles on 2 ranks" not in p.stdout or tag not in p.stdout:
                raise AssertionError("no distributed bench with the wide halo")
            g = number(r"ghost fraction \(ghosts / owned\): mean (\S+),", p.stdout)[0]
            if abs(g / expect - 1) > 0.2:
                raise AssertionError(f"ghost fraction {g} not within 20 % of {expect:.3f}")
        except AssertionError as e:
            failures.append(f"bench --ranks 2 --halo {halo}: exit {p.returncode}: {e}\n{p.stdout}{p.stderr}")
    p = subprocess.run([mpiexec[0], "-np", "2", "--oversubscribe", *mpiexec[1:], BINARY, "bench", "--ranks", "3"],
                       capture_output=True, text=True, timeout=60, env=env)
    if p.returncode != 2 or p.stderr.count("fvpm: error: --ranks 3 under mpirun with 2 ranks") != 1 or p.stdout:
        failures.append(f"--ranks 3 under mpirun -np 2: exit {p.returncode}, expected 2 and one message\n{p.stdout}{p.stderr}")
    if failures:
        sys.exit("FAILED:\n" + "\n".join(failures))
    print(f"ok: ghost fraction {gf_mean} (slab estimate {SLAB_ESTIMATE:.3f}), imbalance {imb}")


if __name__ == "__main__":
    main()
