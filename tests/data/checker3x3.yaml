# A checkerboard of two wall thicknesses (per-cell h), inlet on +y off-centre with a push-fit.
name: checker3x3
material: elite-double-8
rows: 3
cols: 3
d: 30
R: 10
L: 30
t: 3
a: 3
h:
  - [1.5, 2.5, 1.5]
  - [2.5, 1.5, 2.5]
  - [1.5, 2.5, 1.5]
inlet: {side: +y, offset: 5, z: 2, fitting: push-fit}
