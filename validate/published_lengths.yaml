rows:
- sample: L46
  L_mm: 46.0
  added_mm: 0.0
  pcr_kpa: 0.6163
  n: 2
  pattern: diamond
  other_n:
  - 3
  - 0.7921
  unreached: 0
  dofs: 79830
  seconds: 21.8
  measured_kpa: 0.58
  paper_fe_kpa: 0.57
- sample: L46
  L_mm: 47.5
  added_mm: 1.5
  pcr_kpa: 0.5807
  n: 2
  pattern: diamond
  other_n:
  - 3
  - 0.7807
  unreached: 0
  dofs: 81639
  seconds: 14.1
  measured_kpa: 0.58
  paper_fe_kpa: 0.57
- sample: L46
  L_mm: 49.0
  added_mm: 3.0
  pcr_kpa: 0.5505
  n: 2
  pattern: diamond
  other_n:
  - 3
  - 0.7715
  unreached: 0
  dofs: 81219
  seconds: 12.5
  measured_kpa: 0.58
  paper_fe_kpa: 0.57
- sample: L36
  L_mm: 36.0
  added_mm: 0.0
  pcr_kpa: 0.9177
  n: 3
  pattern: three-lobe
  other_n:
  - 2
  - 0.9447
  unreached: 0
  dofs: 67287
  seconds: 8.3
  measured_kpa: 0.79
  paper_fe_kpa: 0.79
- sample: L36
  L_mm: 37.5
  added_mm: 1.5
  pcr_kpa: 0.8804
  n: 2
  pattern: alternating-ellipses
  other_n:
  - 3
  - 0.8903
  unreached: 0
  dofs: 68139
  seconds: 10.2
  measured_kpa: 0.79
  paper_fe_kpa: 0.79
- sample: L36
  L_mm: 39.0
  added_mm: 3.0
  pcr_kpa: 0.824
  n: 2
  pattern: alternating-ellipses
  other_n:
  - 3
  - 0.8673
  unreached: 0
  dofs: 71169
  seconds: 13.1
  measured_kpa: 0.79
  paper_fe_kpa: 0.79
- sample: L25
  L_mm: 25.0
  added_mm: 0.0
  pcr_kpa: 1.397
  n: 3
  pattern: three-lobe
  other_n:
  - 4
  - 1.62
  unreached: 0
  dofs: 52188
  seconds: 9.2
  measured_kpa: 1.13
  paper_fe_kpa: 1.16
- sample: L25
  L_mm: 26.5
  added_mm: 1.5
  pcr_kpa: 1.2787
  n: 3
  pattern: three-lobe
  other_n:
  - 4
  - 1.5456
  unreached: 0
  dofs: 56316
  seconds: 12.0
  measured_kpa: 1.13
  paper_fe_kpa: 1.16
- sample: L25
  L_mm: 28.0
  added_mm: 3.0
  pcr_kpa: 1.1871
  n: 3
  pattern: three-lobe
  other_n:
  - 4
  - 1.4917
  unreached: 0
  dofs: 55116
  seconds: 12.1
  measured_kpa: 1.13
  paper_fe_kpa: 1.16
