# Mold process profile: MSLA resin printer, standard or tough resin, silicone casting.
# Cure-inhibition warning: post-cure resin molds fully (or coat them) before casting platinum
# silicone, otherwise the surface stays tacky.
name: resin
label: MSLA resin (post-cured)
clearance_mm: 0.10
min_wall_mm: 2.0
min_feature_mm: 0.4
min_cast_wall_mm: 0.6
draft_deg: 1.0
key_diameter_mm: 4.0
key_height_mm: 3.0
vent_diameter_mm: 2.0
pour_diameter_mm: 6.0
pour_taper_deg: 10.0
bolt_diameter_mm: 3.4
layer_height_mm: 0.05
bed_mm: [218, 123, 250]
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
    sd: 0.05
    per: cell
    source: >-
      assumption: MSLA printers hold XY dimensions to about +-0.1 mm (2 sd, one to two 50 um pixels);
      the wall is the pin-to-hole gap, whose systematic errors largely cancel: about 0.05 mm sd
  R_mm:
    sd: 0.025
    per: cell
    source: >-
      assumption: the random part of the XY error of an MSLA print, about half a 50 um pixel sd
  L_mm:
    sd: 0.05
    per: part
    source: >-
      assumption: the core's height is printed in Z; one 0.05 mm layer (layer_height_mm above) as sd
  t_mm:
    sd: 0.05
    per: part
    source: >-
      assumption: plate thickness is printed in Z like L; one 0.05 mm layer as sd (FE model only)
  E_rel:
    sd: 0.10
    per: batch
    source: >-
      assumption: 10 % sd of Young's modulus between elastomer batches (mix ratio, degassing, cure
      temperature); the material card gives no spread
