-- sgdb schema, migration 3: goals as data.  The goal an episode must reach
-- (engine/goal.h JSON: facts over the node ids of stage `stage`, the
-- reference world), where it came from ('caller': passed by a user or
-- program, e.g. `sgdb plan --goal`; other sources name the component that
-- produced it), so that a user can see and correct what the robot was asked.
-- One goal per episode; setting it again replaces it.
CREATE TABLE goal (
  episode_id INTEGER PRIMARY KEY REFERENCES episode(episode_id) ON DELETE CASCADE,
  stage      INTEGER NOT NULL,            -- the reference stage of the facts' node ids
  goal       TEXT NOT NULL,               -- engine::Goal JSON, labels beside the ids
  source     TEXT NOT NULL DEFAULT 'caller',
  created    REAL NOT NULL DEFAULT (julianday('now'))
);
