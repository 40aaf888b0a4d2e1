-- sgdb schema, migration 1: the versioned scene-graph store.
--
-- A scene's blueprint is stored once (blueprint_node / blueprint_edge).  An
-- episode (one run of a task) stores only what changes: each row of
-- node_version / edge_version / robot_version holds one version of one node,
-- edge or robot slot, valid for stages [stage_from, stage_to).  The snapshot
-- of (episode, stage S) is, per node, the blueprint row overridden by the
-- episode's latest version with stage_from <= S (present = 0: removed).
--
-- Attribute encoding: operations and position are JSON arrays as text;
-- attr_mask records which attribute keys the source file had
-- (1 color, 2 label, 4 position, 8 operation, 16 state).  uid is the stable
-- identity of a physical object across pick/place (0 = none).

CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
) WITHOUT ROWID;

CREATE TABLE scene (
  scene_id    INTEGER PRIMARY KEY,
  name        TEXT NOT NULL UNIQUE,       -- e.g. 'scene.2'
  grid_number INTEGER UNIQUE,             -- N of scene.N in a GRID dataset (NULL otherwise)
  sg_version  TEXT NOT NULL DEFAULT '1.0' -- the blueprint file's "version"
);

CREATE TABLE blueprint_node (
  scene_id   INTEGER NOT NULL REFERENCES scene(scene_id) ON DELETE CASCADE,
  node_id    INTEGER NOT NULL,
  type       TEXT NOT NULL,
  color      TEXT NOT NULL,
  label      TEXT NOT NULL,
  state      TEXT NOT NULL,
  operations TEXT NOT NULL,
  position   TEXT NOT NULL,
  attr_mask  INTEGER NOT NULL,
  uid        INTEGER NOT NULL,
  PRIMARY KEY (scene_id, node_id)
) WITHOUT ROWID;

CREATE TABLE blueprint_edge (
  scene_id INTEGER NOT NULL REFERENCES scene(scene_id) ON DELETE CASCADE,
  edge_id  INTEGER NOT NULL,
  type     TEXT NOT NULL,
  source   INTEGER NOT NULL,
  target   INTEGER NOT NULL,
  label    TEXT NOT NULL,
  PRIMARY KEY (scene_id, edge_id)
) WITHOUT ROWID;

CREATE TABLE task (
  task_id     INTEGER PRIMARY KEY,
  scene_id    INTEGER NOT NULL REFERENCES scene(scene_id) ON DELETE CASCADE,
  grid_id     INTEGER NOT NULL,             -- K of scene.N.instr.K
  ord         INTEGER NOT NULL,             -- position in scene.N.instr.json
  type        TEXT NOT NULL,
  instruction TEXT NOT NULL,
  UNIQUE (scene_id, grid_id)
);

CREATE TABLE task_subtask (
  task_id INTEGER NOT NULL REFERENCES task(task_id) ON DELETE CASCADE,
  idx     INTEGER NOT NULL,
  action  TEXT NOT NULL,
  label   TEXT NOT NULL,
  node_id INTEGER NOT NULL,
  PRIMARY KEY (task_id, idx)
) WITHOUT ROWID;

CREATE TABLE episode (
  episode_id  INTEGER PRIMARY KEY,
  scene_id    INTEGER NOT NULL REFERENCES scene(scene_id) ON DELETE CASCADE,
  task_id     INTEGER REFERENCES task(task_id) ON DELETE SET NULL,
  instruction TEXT NOT NULL DEFAULT '',
  origin      TEXT NOT NULL DEFAULT 'api',  -- 'import' | 'plan' | 'api' | 'generate'
  profile     TEXT NOT NULL DEFAULT 'grid', -- effect profile used by the updater
  finished    INTEGER NOT NULL DEFAULT 0,   -- 1 after a finish subtask
  created     REAL NOT NULL DEFAULT (julianday('now'))
);
CREATE INDEX episode_by_task ON episode(task_id);

-- One row per stage.  `cause` is how the stage came to be ('initial',
-- 'subtask': the previous stage's subtask applied, 'observation': an external
-- change written by a sensor or person); `subtask` is the subtask executed AT
-- this stage (GRID's convention: stage S is the input of subtask S), NULL
-- while none has been executed.
CREATE TABLE stage (
  episode_id INTEGER NOT NULL REFERENCES episode(episode_id) ON DELETE CASCADE,
  stage      INTEGER NOT NULL,
  cause      TEXT NOT NULL,
  subtask    TEXT,
  sg_version TEXT NOT NULL DEFAULT '1.0',
  PRIMARY KEY (episode_id, stage)
) WITHOUT ROWID;

-- Node ids an episode has versions of (bounds the snapshot read by the
-- number of touched nodes, not by the length of the history).
CREATE TABLE episode_node (
  episode_id INTEGER NOT NULL REFERENCES episode(episode_id) ON DELETE CASCADE,
  node_id    INTEGER NOT NULL,
  PRIMARY KEY (episode_id, node_id)
) WITHOUT ROWID;

CREATE TABLE node_version (
  episode_id INTEGER NOT NULL REFERENCES episode(episode_id) ON DELETE CASCADE,
  node_id    INTEGER NOT NULL,
  stage_from INTEGER NOT NULL,
  stage_to   INTEGER NOT NULL DEFAULT 2147483647,  -- exclusive; max = still valid
  present    INTEGER NOT NULL DEFAULT 1,
  type       TEXT NOT NULL DEFAULT '',
  color      TEXT NOT NULL DEFAULT '',
  label      TEXT NOT NULL DEFAULT '',
  state      TEXT NOT NULL DEFAULT '',
  operations TEXT NOT NULL DEFAULT '[]',
  position   TEXT NOT NULL DEFAULT '[]',
  attr_mask  INTEGER NOT NULL DEFAULT 31,
  uid        INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY (episode_id, node_id, stage_from)
) WITHOUT ROWID;

CREATE TABLE episode_edge (
  episode_id INTEGER NOT NULL REFERENCES episode(episode_id) ON DELETE CASCADE,
  edge_id    INTEGER NOT NULL,
  PRIMARY KEY (episode_id, edge_id)
) WITHOUT ROWID;

CREATE TABLE edge_version (
  episode_id INTEGER NOT NULL REFERENCES episode(episode_id) ON DELETE CASCADE,
  edge_id    INTEGER NOT NULL,
  stage_from INTEGER NOT NULL,
  stage_to   INTEGER NOT NULL DEFAULT 2147483647,
  present    INTEGER NOT NULL DEFAULT 1,
  type       TEXT NOT NULL DEFAULT '',
  source     INTEGER NOT NULL DEFAULT 0,
  target     INTEGER NOT NULL DEFAULT 0,
  label      TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (episode_id, edge_id, stage_from)
) WITHOUT ROWID;

-- Robot graph slots 0 robot, 1 near, 2 held, 3 room.  Stage 0 of an episode
-- has all four; later rows only where a slot changed.
CREATE TABLE robot_version (
  episode_id INTEGER NOT NULL REFERENCES episode(episode_id) ON DELETE CASCADE,
  slot       INTEGER NOT NULL CHECK (slot BETWEEN 0 AND 3),
  stage_from INTEGER NOT NULL,
  stage_to   INTEGER NOT NULL DEFAULT 2147483647,
  type       TEXT NOT NULL DEFAULT '',
  color      TEXT NOT NULL DEFAULT '',
  label      TEXT NOT NULL DEFAULT '',
  state      TEXT NOT NULL DEFAULT '',
  operations TEXT NOT NULL DEFAULT '[]',
  position   TEXT NOT NULL DEFAULT '[]',
  attr_mask  INTEGER NOT NULL DEFAULT 31,
  uid        INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY (episode_id, slot, stage_from)
) WITHOUT ROWID;

-- Text-encoder cache: embeddings keyed by encoder id + 64-bit text hash.
CREATE TABLE embedding (
  encoder_id TEXT NOT NULL,
  text_hash  INTEGER NOT NULL,
  dim        INTEGER NOT NULL,
  vec        BLOB NOT NULL,     -- the encoding, serialised by the planner (tokens, words, sentence)
  PRIMARY KEY (encoder_id, text_hash)
) WITHOUT ROWID;
