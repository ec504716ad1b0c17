-- Schema version 3: a smudge pair's footprint threshold set by the person (the pigment
-- density, as a fraction of the background stroke's full density, where the finger's trail
-- ends). NULL: extraction's default.
ALTER TABLE annotations ADD COLUMN footprint_density REAL;
