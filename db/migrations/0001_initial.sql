-- Schema version 1: media, calibrations, captures, exemplars, annotations, derived data.
CREATE TABLE media (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE CHECK (length(name) BETWEEN 1 AND 200),
  description TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE TABLE calibrations (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL DEFAULT '',
  white_r REAL NOT NULL,
  white_g REAL NOT NULL,
  white_b REAL NOT NULL,
  flat_field BLOB,
  homography TEXT,
  rectified_w INTEGER NOT NULL DEFAULT 0 CHECK (rectified_w >= 0),
  rectified_h INTEGER NOT NULL DEFAULT 0 CHECK (rectified_h >= 0),
  px_per_mm REAL,
  params_json TEXT NOT NULL DEFAULT '{}',
  created_at TEXT NOT NULL
);
CREATE TABLE captures (
  id INTEGER PRIMARY KEY,
  medium_id INTEGER NOT NULL REFERENCES media(id) ON DELETE CASCADE,
  bytes BLOB NOT NULL,
  sha256 TEXT NOT NULL CHECK (length(sha256) = 64),
  format TEXT NOT NULL CHECK (format IN ('jpeg', 'png', 'tiff', 'raw')),
  width INTEGER NOT NULL CHECK (width >= 0),
  height INTEGER NOT NULL CHECK (height >= 0),
  source TEXT NOT NULL DEFAULT '',
  camera_model TEXT NOT NULL DEFAULT '',
  camera_serial TEXT NOT NULL DEFAULT '',
  port TEXT NOT NULL DEFAULT '',
  taken_at TEXT NOT NULL DEFAULT '',
  original_name TEXT NOT NULL DEFAULT '',
  calibration_id INTEGER REFERENCES calibrations(id) ON DELETE SET NULL,
  UNIQUE (medium_id, sha256)
);
CREATE TABLE exemplars (
  id INTEGER PRIMARY KEY,
  medium_id INTEGER NOT NULL REFERENCES media(id) ON DELETE CASCADE,
  capture_id INTEGER NOT NULL REFERENCES captures(id) ON DELETE CASCADE,
  role TEXT NOT NULL CHECK (role IN ('shape', 'smear', 'smudge')),
  name TEXT NOT NULL CHECK (length(name) BETWEEN 1 AND 200),
  state TEXT NOT NULL DEFAULT 'annotated' CHECK (state IN ('annotated', 'extracted', 'failed')),
  failure_reason TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL,
  UNIQUE (medium_id, name)
);
CREATE TABLE annotations (
  exemplar_id INTEGER PRIMARY KEY REFERENCES exemplars(id) ON DELETE CASCADE,
  region_x INTEGER NOT NULL,
  region_y INTEGER NOT NULL,
  region_w INTEGER NOT NULL CHECK (region_w >= 0),
  region_h INTEGER NOT NULL CHECK (region_h >= 0),
  spine TEXT NOT NULL DEFAULT '[]',
  background_spine TEXT NOT NULL DEFAULT '[]',
  mask BLOB,
  foreground_mask BLOB,
  background_mask BLOB,
  attenuation_mask BLOB,
  mask_threshold REAL,
  before_capture_id INTEGER REFERENCES captures(id) ON DELETE SET NULL,
  before_alignment TEXT
);
CREATE TABLE derived (
  exemplar_id INTEGER NOT NULL REFERENCES exemplars(id) ON DELETE CASCADE,
  name TEXT NOT NULL CHECK (length(name) BETWEEN 1 AND 100),
  image BLOB,
  json TEXT,
  PRIMARY KEY (exemplar_id, name)
);
