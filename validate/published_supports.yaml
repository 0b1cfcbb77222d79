rows:
- sample: L46
  walls: clamped
  pcr_kpa: 0.5894
  n: 2
  pattern: diamond
  mode1_cells: 12
  inner_cells_pcr_kpa:
  - 0.6012
  - 0.6012
  unreached: 0
  mesh_change: 0.00382
  dofs: 127782
  seconds: 18.3
  measured_kpa: 0.58
  paper_fe_kpa: 0.57
- sample: L46
  walls: free
  pcr_kpa: 0.5016
  n: 2
  pattern: diamond
  mode1_cells: 4
  inner_cells_pcr_kpa:
  - 0.6353
  - 0.6353
  unreached: 0
  mesh_change: 0.00316
  dofs: 142734
  seconds: 37.7
  measured_kpa: 0.58
  paper_fe_kpa: 0.57
- sample: L36
  walls: clamped
  pcr_kpa: 0.8965
  n: 2
  pattern: alternating-ellipses
  mode1_cells: 2
  inner_cells_pcr_kpa:
  - 0.8972
  - 0.9034
  unreached: 0
  mesh_change: 0.006
  dofs: 106236
  seconds: 14.2
  measured_kpa: 0.79
  paper_fe_kpa: 0.79
- sample: L36
  walls: free
  pcr_kpa: 0.7387
  n: 2
  pattern: alternating-ellipses
  mode1_cells: 9
  inner_cells_pcr_kpa:
  - 0.9399
  - 0.9399
  unreached: 0
  mesh_change: 0.00391
  dofs: 120468
  seconds: 42.7
  measured_kpa: 0.79
  paper_fe_kpa: 0.79
- sample: L25
  walls: clamped
  pcr_kpa: 1.2504
  n: 3
  pattern: localized
  mode1_cells: 2
  inner_cells_pcr_kpa:
  - 1.39
  - 1.39
  unreached: 0
  mesh_change: 0.0097
  dofs: 83250
  seconds: 18.4
  measured_kpa: 1.13
  paper_fe_kpa: 1.16
- sample: L25
  walls: free
  pcr_kpa: 1.1471
  n: 3
  pattern: localized
  mode1_cells: 1
  inner_cells_pcr_kpa:
  - 1.3934
  - 1.3934
  unreached: 0
  mesh_change: 0.00818
  dofs: 94800
  seconds: 21.2
  measured_kpa: 1.13
  paper_fe_kpa: 1.16
