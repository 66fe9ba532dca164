#!/usr/bin/env python3
"""BROAD trials from the dataset's own files, converted to the CSV layout of ../shared/broad/README.md, and the
reference figures of VQF (online and offline, the `vqf` package from PyPI at its defaults) on each of them.

Called by scripts/broad-heldout.mjs with the packages it installs (numpy, scipy, vqf) in a virtual environment:

    broad_trials.py BROAD_GIT_DIR OUT_DIR [TRIAL…]

BROAD_GIT_DIR is a clone of https://github.com/dlaidig/broad (a bare one works: files are read with `git show`).
Every trial whose data_mat/ (MAT 5, scipy) or data_hdf5/ (HDF5, h5py when installed) file is in that clone is
written as OUT_DIR/NAME.csv.gz; OUT_DIR/vqf_reference.json gets {trial: {"vqf": total_deg, "vqf_offline": …}},
the BROAD metric (total RMSE over the movement phase, no alignment) of VQF run from its own initial state.

Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD—A Benchmark for Robust Inertial Orientation Estimation",
Data 6(7):72, 2021, CC BY 4.0. The converted files stay in the cache; nothing of them is committed.
"""

import gzip
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import scipy.io as spio
import vqf


def git_files(git_dir):
    out = subprocess.run(['git', '-C', git_dir, 'ls-tree', '-r', '--name-only', 'HEAD'], check=True,
                         capture_output=True, text=True).stdout
    return out.split()


def git_bytes(git_dir, path):
    """The file's bytes, or None when the clone lacks them (a partial copy may list files it does not hold)."""
    r = subprocess.run(['git', '-C', git_dir, 'show', f'HEAD:{path}'], capture_output=True)
    return r.stdout if r.returncode == 0 and r.stdout else None


def load_trial(git_dir, name, files):
    """The trial's arrays: imu_acc (m/s²), imu_gyr (rad/s), imu_mag (µT), opt_quat, movement, sampling_rate."""
    mat = f'data_mat/{name}.mat'
    if mat in files:
        raw = git_bytes(git_dir, mat)
        if raw is not None:
            d = spio.loadmat(io.BytesIO(raw))
            return {k: np.asarray(d[k]) for k in ('imu_acc', 'imu_gyr', 'imu_mag', 'opt_quat', 'movement',
                                                   'sampling_rate')}
    h5 = f'data_hdf5/{name}.hdf5'
    if h5 in files:
        raw = git_bytes(git_dir, h5)
        if raw is not None:
            try:
                import h5py
            except ImportError:
                return None
            with h5py.File(io.BytesIO(raw), 'r') as f:
                d = {k: np.asarray(f[k]) for k in ('imu_acc', 'imu_gyr', 'imu_mag', 'opt_quat', 'movement')}
                d['sampling_rate'] = np.asarray(f.attrs['sampling_rate'])
                return d
    return None


def rmse_total_deg(quat, opt_quat, movement):
    """BROAD's total error: 2·acos|w| of q_est ⊗ q_ref*, RMSE over the movement phase where q_ref is valid."""
    q = quat / np.linalg.norm(quat, axis=1)[:, None]
    r = opt_quat / np.linalg.norm(opt_quat, axis=1)[:, None]
    w = q[:, 0] * r[:, 0] + q[:, 1] * r[:, 1] + q[:, 2] * r[:, 2] + q[:, 3] * r[:, 3]
    keep = movement & np.all(np.isfinite(r), axis=1)
    err = 2 * np.arccos(np.clip(np.abs(w[keep]), 0, 1))
    return float(np.rad2deg(np.sqrt(np.mean(err ** 2))))


def write_csv(path, d):
    n = d['imu_acc'].shape[0]
    fs = float(np.squeeze(d['sampling_rate']))
    t = np.arange(n) / fs
    acc, gyr, mag, opt = d['imu_acc'], d['imu_gyr'], d['imu_mag'], d['opt_quat']
    movement = d['movement'].reshape(-1).astype(int)
    lines = ['t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,mag_x,mag_y,mag_z,opt_qw,opt_qx,opt_qy,opt_qz,movement']
    for i in range(n):
        q = opt[i]
        qs = ','.join('NaN' if not np.isfinite(v) else f'{v:.8f}' for v in q)
        lines.append(f'{t[i]:.6f},{acc[i, 0]:.5f},{acc[i, 1]:.5f},{acc[i, 2]:.5f},'
                     f'{gyr[i, 0]:.6f},{gyr[i, 1]:.6f},{gyr[i, 2]:.6f},'
                     f'{mag[i, 0]:.4f},{mag[i, 1]:.4f},{mag[i, 2]:.4f},{qs},{movement[i]}')
    with gzip.open(path, 'wt', compresslevel=6) as f:
        f.write('\n'.join(lines) + '\n')


def main():
    git_dir, out_dir, only = sys.argv[1], Path(sys.argv[2]), set(sys.argv[3:])
    out_dir.mkdir(parents=True, exist_ok=True)
    files = set(git_files(git_dir))
    trials = json.loads(git_bytes(git_dir, 'data_mat/trials.json') or git_bytes(git_dir, 'data_hdf5/trials.json'))
    ref_path = out_dir / 'vqf_reference.json'
    reference = json.loads(ref_path.read_text()) if ref_path.exists() else {}
    missing = []
    for name in sorted(trials['trials']):
        if only and name not in only:
            continue
        csv = out_dir / f'{name}.csv.gz'
        if csv.exists() and name in reference:
            continue
        d = load_trial(git_dir, name, files)
        if d is None:
            missing.append(name)
            continue
        for k in ('imu_acc', 'imu_gyr', 'imu_mag'):
            d[k] = np.ascontiguousarray(d[k], dtype=float)
        d['movement'] = d['movement'].reshape(-1).astype(bool)
        ts = 1.0 / float(np.squeeze(d['sampling_rate']))
        online = vqf.VQF(ts).updateBatch(d['imu_gyr'], d['imu_acc'], d['imu_mag'])['quat9D']
        offline = vqf.offlineVQF(d['imu_gyr'], d['imu_acc'], d['imu_mag'], ts)['quat9D']
        reference[name] = {
            'vqf': rmse_total_deg(online, d['opt_quat'], d['movement']),
            'vqf_offline': rmse_total_deg(offline, d['opt_quat'], d['movement']),
        }
        write_csv(csv, d)
        ref_path.write_text(json.dumps(reference, indent=1, sort_keys=True) + '\n')
        print(f'{name}: VQF {reference[name]["vqf"]:.2f}°, offline VQF {reference[name]["vqf_offline"]:.2f}°',
              file=sys.stderr)
    if missing:
        print(f'not in this copy of BROAD (files too large for it?): {", ".join(missing)}', file=sys.stderr)


if __name__ == '__main__':
    main()
