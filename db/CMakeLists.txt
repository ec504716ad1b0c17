# db/: the media library (owned by the db work). Target: realbrush_db (alias realbrush::db), rb-media.
