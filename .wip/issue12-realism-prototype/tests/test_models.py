"""Unit checks of the two models against the copied kernel (run: python tests/test_models.py)."""
import sys, pathlib
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import numpy as np
import basepath
from basepath import rigid_body, vehicle
from adaptive_ekf import AdaptiveEKF, AdaptiveEKFConfig, SPLIT_SCALES
from plant_effects import EffectsPlant, PlantEffects

rng = np.random.default_rng(1)
nom = vehicle.VehicleDynamics(basepath.NOMINAL)
worst = {}
for trial in range(50):
    x = np.concatenate((0.5 * rng.standard_normal(6), 3 * rng.standard_normal(3), 0.4 * rng.standard_normal(3)))
    tau = 50 * rng.standard_normal(6)
    current = np.array([0.2 * rng.standard_normal(), 0.2 * rng.standard_normal(), 0.0])
    # 1. filter model (no scale, current as a state) == kernel state_derivative with that current
    f = AdaptiveEKF(AdaptiveEKFConfig(scales=(), estimate_current=True))
    xa = np.concatenate((x, current[:2]))
    kern = rigid_body.state_derivative(x, tau, nom.drag, nom.inverse_mass, nom.added_mass, current)
    worst["filter f vs kernel (current)"] = max(worst.get("filter f vs kernel (current)", 0),
                                               np.max(np.abs(f.derivative(xa, tau)[:12] - kern)))
    # 2. complex-step A (no current) == the kernel's analytic state_jacobian (eq 39)
    g = AdaptiveEKF(AdaptiveEKFConfig(scales=()))
    a, f0 = g.jacobian(x, tau)
    ana = rigid_body.state_jacobian(x, nom.drag, nom.inverse_mass)
    worst["complex-step A vs analytic eq 39"] = max(worst.get("complex-step A vs analytic eq 39", 0),
                                                    np.max(np.abs(a - ana)))
    # 3. complex-step A of the full augmented model == central differences
    h = AdaptiveEKF(AdaptiveEKFConfig(scales=SPLIT_SCALES, estimate_current=True, estimate_gyro_bias=True,
                                      estimate_compass_bias=True, force_bias_dofs=("w", "q"), coriolis=True,
                                      current_time=100.0))
    xf = np.concatenate((x, 0.3 * rng.standard_normal(8), current[:2], np.zeros(4), [3.0, 1.0]))
    a, _ = h.jacobian(xf, tau)
    num = np.zeros_like(a)
    for j in range(h.n):
        e = np.zeros(h.n); e[j] = 1e-6
        num[:, j] = (h.derivative(xf + e, tau) - h.derivative(xf - e, tau)) / 2e-6
    worst["complex-step A vs central differences (full)"] = max(
        worst.get("complex-step A vs central differences (full)", 0), np.max(np.abs(a - num)))
    # 4. plant's full numpy model with every effect off == the kernel
    plant = EffectsPlant(PlantEffects(current_ned=tuple(current)))
    plant.current[:] = current
    worst["plant full model vs kernel"] = max(worst.get("plant full model vs kernel", 0),
        np.max(np.abs(plant.full_derivative(x, np.linalg.solve(nom.allocation, tau)) - kern)))
    # 5. filter with coriolis == plant with coriolis (diagonal masses, scale s)
    s = np.exp(0.3 * rng.standard_normal())
    pc = EffectsPlant(PlantEffects(coriolis=True, hydro_scale=s, current_ned=tuple(current)))
    fc = AdaptiveEKF(AdaptiveEKFConfig(coriolis=True, estimate_current=True))
    xc = np.concatenate((x, [np.log(s)], current[:2]))
    worst["filter vs plant, coriolis + current + scale"] = max(
        worst.get("filter vs plant, coriolis + current + scale", 0),
        np.max(np.abs(fc.derivative(xc, tau)[:12] - pc.full_derivative(x, np.linalg.solve(nom.allocation, tau)))))
for k, v in worst.items():
    print(f"{k:50s} max abs difference {v:.2e}")
assert worst["filter f vs kernel (current)"] < 1e-12
assert worst["complex-step A vs analytic eq 39"] < 1e-12
assert worst["complex-step A vs central differences (full)"] < 1e-6
assert worst["plant full model vs kernel"] < 1e-12
assert worst["filter vs plant, coriolis + current + scale"] < 1e-12
print("ok")
