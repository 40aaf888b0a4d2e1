-- sgdb schema, migration 2: plain SQL views over the versioned tables, for
-- tools that speak only SQL (no sgdb extension needed).  Stage intervals are
-- [stage_from, stage_to) with stage_to NULL while the version is still valid.
-- The sgdb functions (scene_at, diff, history, ...) are in query/.

-- One row per episode: its scene, task and stage range.
CREATE VIEW v_episodes AS
SELECT e.episode_id,
       e.scene_id,
       s.name                                   AS scene_name,
       s.grid_number,
       e.task_id,
       t.grid_id                                AS task_grid_id,
       t.type                                   AS task_type,
       CASE WHEN e.instruction <> '' THEN e.instruction ELSE t.instruction END AS instruction,
       e.origin,
       e.profile,
       e.finished,
       (SELECT count(*) FROM stage g WHERE g.episode_id = e.episode_id)     AS stages,
       (SELECT max(stage) FROM stage g WHERE g.episode_id = e.episode_id)   AS latest_stage,
       datetime(e.created)                      AS created
FROM episode e
JOIN scene s ON s.scene_id = e.scene_id
LEFT JOIN task t ON t.task_id = e.task_id;

-- One row per stage, with the subtask executed at it split into its parts
-- ("ACTION LABEL ID") and the task's ground-truth subtask for that position.
CREATE VIEW v_stages AS
SELECT g.episode_id,
       g.stage,
       g.cause,
       g.subtask,
       CASE WHEN g.subtask IS NULL THEN NULL
            ELSE substr(g.subtask, 1, instr(g.subtask, ' ') - 1) END        AS action,
       CASE WHEN g.subtask IS NULL THEN NULL
            ELSE trim(substr(g.subtask, instr(g.subtask, ' ') + 1,
                             length(rtrim(g.subtask, '0123456789')) - instr(g.subtask, ' ')))
       END                                                                   AS object_label,
       CASE WHEN g.subtask IS NULL THEN NULL
            ELSE CAST(substr(g.subtask, length(rtrim(g.subtask, '0123456789')) + 1) AS INTEGER)
       END                                                                   AS object_node,
       ts.action || ' ' || ts.label || ' ' || ts.node_id                     AS ground_truth,
       g.stage = (SELECT max(stage) FROM stage x WHERE x.episode_id = g.episode_id) AS is_latest
FROM stage g
JOIN episode e ON e.episode_id = g.episode_id
LEFT JOIN task_subtask ts ON ts.task_id = e.task_id AND ts.idx = g.stage;

-- One row per task, its ground-truth subtasks as one text ("a; b; c").
CREATE VIEW v_tasks AS
SELECT t.task_id,
       t.scene_id,
       t.grid_id,
       t.type,
       t.instruction,
       (SELECT count(*) FROM task_subtask x WHERE x.task_id = t.task_id) AS subtask_count,
       (SELECT group_concat(action || ' ' || label || ' ' || node_id, '; ')
          FROM (SELECT action, label, node_id FROM task_subtask x
                 WHERE x.task_id = t.task_id ORDER BY idx))                 AS subtasks
FROM task t;

-- Node versions: the blueprint row is what holds where an episode has none.
-- `label` is the version's own; `blueprint_label` the node's blueprint label
-- (NULL for nodes an episode added), useful for removed (present = 0) rows.
CREATE VIEW v_node_versions AS
SELECT v.episode_id,
       v.node_id,
       v.stage_from,
       NULLIF(v.stage_to, 2147483647)           AS stage_to,
       v.present,
       v.type,
       v.label,
       v.color,
       v.state,
       v.operations,
       v.position,
       v.uid,
       b.label                                  AS blueprint_label
FROM node_version v
JOIN episode e ON e.episode_id = v.episode_id
LEFT JOIN blueprint_node b ON b.scene_id = e.scene_id AND b.node_id = v.node_id;

CREATE VIEW v_edge_versions AS
SELECT v.episode_id,
       v.edge_id,
       v.stage_from,
       NULLIF(v.stage_to, 2147483647)           AS stage_to,
       v.present,
       v.type,
       v.source,
       v.target,
       v.label
FROM edge_version v;

CREATE VIEW v_robot_versions AS
SELECT v.episode_id,
       v.slot,
       CASE v.slot WHEN 0 THEN 'robot' WHEN 1 THEN 'near' WHEN 2 THEN 'held'
                   ELSE 'room' END              AS slot_name,
       v.stage_from,
       NULLIF(v.stage_to, 2147483647)           AS stage_to,
       v.type,
       v.label,
       v.color,
       v.state,
       v.uid
FROM robot_version v;
