# Mold process profile: FDM printer, 0.4 mm nozzle, PLA or PETG molds, silicone casting.
# Sources: common practice for small silicone molds (0.2-0.3 mm clearance, 3-4 mm walls,
# >= 1 deg draft, 3 mm vents, tapered pour hole).
name: fdm-0.4
label: FDM, 0.4 mm nozzle (PLA/PETG)
clearance_mm: 0.25        # gap between mating mold parts
min_wall_mm: 3.0          # thinnest mold wall
min_feature_mm: 0.8       # thinnest printable pin or rib (two perimeters)
min_cast_wall_mm: 1.0     # thinnest elastomer wall the process casts reliably
draft_deg: 1.5            # draft on cores and pins
key_diameter_mm: 5.0      # registration pin diameter
key_height_mm: 4.0
vent_diameter_mm: 3.0
pour_diameter_mm: 8.0     # pour hole, top (tapered to the cavity)
pour_taper_deg: 10.0
bolt_diameter_mm: 3.4     # M3 clearance holes for clamping screws
layer_height_mm: 0.2
bed_mm: [220, 220, 250]   # x, y, z build volume
# Casting keys (sponge-fab molds; see README "Casting molds"):
pin_draft_deg: 0.0        # draft on pore pins and the core's holes; 0 keeps R and h exact (see README)
socket_depth_mm: 2.0      # how deep each pore pin's tip sits in the core's base
align_depth_mm: 6.0       # how far mold B's alignment pins reach into the tray's pores
bond_layer_mm: 0.3        # fresh elastomer brushed on to bond the tray to the top plate
waste_margin: 0.15        # extra elastomer mixed per pour (cup, stirrer, froth)
min_batch_g: 5.0          # smallest batch worth mixing
# Fabrication tolerances for `sponge-fab tolerance` (Monte Carlo): one standard deviation (sd) of a
# normal error, drawn per cell, per part or per elastomer batch. These are ASSUMPTIONS from typical
# printer and material behaviour, not measurements of a particular printer; measure yours and
# replace them.
tolerances:
  h_mm:
    sd: 0.10
    per: cell
    source: >-
      assumption: a tuned desktop FDM printer holds XY dimensions to about +-0.2 mm (2 sd); the wall
      is the gap between a printed pin and a printed hole, whose systematic errors (over-extrusion,
      shrinkage) largely cancel, leaving about 0.1 mm sd per cell
  R_mm:
    sd: 0.05
    per: cell
    source: >-
      assumption: the pore radius is the mean of the pin and hole radii; the random part of the XY
      error of a 0.4 mm nozzle print, about 0.05 mm sd per cell
  L_mm:
    sd: 0.10
    per: part
    source: >-
      assumption: the cylinder length is set by the core's height, printed in Z; half a 0.2 mm
      layer (layer_height_mm above) as sd
  t_mm:
    sd: 0.10
    per: part
    source: >-
      assumption: plate thickness is printed in Z like L; half a 0.2 mm layer as sd (t enters the FE
      model only, not the analytical one)
  E_rel:
    sd: 0.10
    per: batch
    source: >-
      assumption: 10 % sd of Young's modulus between elastomer batches (mix ratio, degassing, cure
      temperature); the material card (sponge_fab/data/materials.yaml) gives no spread, and the
      +-2 Shore A hardness tolerance silicone datasheets usually quote is of the same order
