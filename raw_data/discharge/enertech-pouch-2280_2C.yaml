kind: discharge
rig: laboratory of Ai et al. (2020), see notes
notes: 'real data: constant-current discharge at 2C of an Enertech 2.28 A h Li-ion polymer pouch cell,
  1 Hz. current_A is not measured: it is 2 x 2.28 A h = 4.56 A (0 A at t = 0 s, the rest sample). Source:
  Ai, Kraft, Sturm, Jossen & Wu, J. Electrochem. Soc. 167 (2020) 013512, doi:10.1149/2.0122001JES; data
  file from PyBaMM (BSD-3, LICENSE.pybamm)'
battery: {type: enertech-pouch-2280, cells_series: 1, capacity_mAh: 2280.0, initial_soc: 1.0, cutoff_V_per_cell: 3.0}
