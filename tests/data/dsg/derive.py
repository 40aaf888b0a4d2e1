#!/usr/bin/env python3
"""Derives the DSG test fixtures of this folder from the upstream files.

    git --git-dir=Spark-DSG/.git show be110f394bbc6d74e0390f77d41b11aae175fd0c:python/tests/resources/apartment_dsg.json > apartment_dsg.json
    git --git-dir=Hydra/.git show 2e58a35baea629eee8838409771876acff015daf:config/label_spaces/uhumans2_apartment_label_space.yaml > uhumans2_apartment_label_space.yaml
    python3 derive.py apartment_dsg.json uhumans2_apartment_label_space.yaml OUT_DIR

Writes OUT_DIR/apartment_excerpt.json (the upstream legacy layout, a subset
of its nodes and edges), OUT_DIR/apartment_v1.1.3.json (the same subset in
the layout Spark-DSG 1.1.3 writes) and OUT_DIR/uhumans2_apartment_labels.json
(Hydra's label names as JSON).  See README.md for what is kept.
"""
import json
import re
import sys
from collections import deque


def sym(i):
    return "%s(%d)" % (chr(i >> 56), i & ((1 << 56) - 1))


def main(dsg_path, labels_path, out):
    d = json.load(open(dsg_path))
    by_id = {n["id"]: n for n in d["nodes"]}
    layer = {n["id"]: n["layer"] for n in d["nodes"]}
    adj = {i: set() for i in by_id}
    for e in d["edges"]:
        adj[e["source"]].add(e["target"])
        adj[e["target"]].add(e["source"])

    objects = [i for i, n in by_id.items() if n["layer"] == 2 and "prefix" not in n]
    rooms = [i for i in by_id if layer[i] == 4]
    buildings = [i for i in by_id if layer[i] == 5]
    agents = sorted(i for i, n in by_id.items() if "prefix" in n)[:3]

    # Each object's places, and the shortest place path from them to a place
    # that has a room.
    keep_places = set()
    for o in objects:
        for p in adj[o]:
            if layer[p] != 3:
                continue
            prev = {p: None}
            q = deque([p])
            end = None
            while q:
                c = q.popleft()
                if any(layer[x] == 4 for x in adj[c]):
                    end = c
                    break
                for x in adj[c]:
                    if layer[x] == 3 and x not in prev:
                        prev[x] = c
                        q.append(x)
            c = end if end is not None else p
            while c is not None:
                keep_places.add(c)
                c = prev[c]

    keep = set(objects) | set(rooms) | set(buildings) | set(agents) | keep_places
    nodes = []
    for n in d["nodes"]:
        if n["id"] not in keep:
            continue
        n = json.loads(json.dumps(n))
        a = n["attributes"]
        # Mesh vertex and deformation-graph indices: meaningless without the
        # mesh and the deformation graph (neither is kept).
        for k in ("mesh_connections", "voxblox_mesh_connections", "pcl_mesh_connections",
                  "deformation_connections"):
            if k in a:
                a[k] = []
        nodes.append(n)
    edges = [e for e in d["edges"] if e["source"] in keep and e["target"] in keep]

    legacy = {
        "directed": d["directed"],
        "edges": edges,
        "layer_ids": d["layer_ids"],
        "mesh_edges": [],
        "mesh_layer_id": d["mesh_layer_id"],
        "multigraph": d["multigraph"],
        "nodes": nodes,
    }
    with open(out + "/apartment_excerpt.json", "w") as f:
        json.dump(legacy, f, sort_keys=True)
        f.write("\n")

    # Hydra's label names (the YAML's label_names list, read line by line).
    names = []
    for line in open(labels_path):
        m = re.match(r"\s*-\s*\{label:\s*(\d+),\s*name:\s*([^}]+)\}", line)
        if m:
            names.append({"label": int(m.group(1)), "name": m.group(2).strip()})
    with open(out + "/uhumans2_apartment_labels.json", "w") as f:
        json.dump({"label_names": names}, f)
        f.write("\n")

    # The same subset as Spark-DSG 1.1.3 writes it (io::json::writeGraph):
    # header, partitions, layer keys and names, colours as {r,g,b,a}, boxes as
    # dimensions + centre, the agent timestamp inside the attributes, and the
    # object label space in the metadata (Labelspace::save, "_l2p0").
    def bbox(b):
        if b["type"] == "INVALID":
            return {"type": "INVALID", "dimensions": [0.0, 0.0, 0.0],
                    "world_P_center": [0.0, 0.0, 0.0],
                    "world_R_center": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}}
        return {"type": b["type"],
                "dimensions": [b["max"][k] - b["min"][k] for k in range(3)],
                "world_P_center": b["world_P_center"],
                "world_R_center": b["world_R_center"]}

    new_nodes = []
    for n in nodes:
        a = json.loads(json.dumps(n["attributes"]))
        a["metadata"] = {}
        a["is_predicted"] = False
        if "color" in a:
            c = a["color"]
            a["color"] = {"r": c[0], "g": c[1], "b": c[2], "a": 255}
        if "bounding_box" in a:
            a["bounding_box"] = bbox(a["bounding_box"])
        partition = 0
        if "prefix" in n:
            partition = n["prefix"]
            a["timestamp"] = n["timestamp"]
        new_nodes.append({"id": n["id"], "layer": n["layer"], "partition": partition,
                          "attributes": a})
    new_edges = []
    for e in edges:
        info = dict(e["info"])
        info["metadata"] = {}
        new_edges.append({"source": e["source"], "target": e["target"], "info": info})
    current = {
        "SPARK_DSG_header": {"project_name": "main",
                             "version": {"major": 1, "minor": 1, "patch": 3}},
        "directed": False,
        "multigraph": False,
        "nodes": new_nodes,
        "edges": new_edges,
        "layer_keys": [{"layer": l, "partition": 0} for l in d["layer_ids"]],
        "layer_names": {"OBJECTS": {"layer": 2, "partition": 0},
                        "PLACES": {"layer": 3, "partition": 0},
                        "ROOMS": {"layer": 4, "partition": 0},
                        "BUILDINGS": {"layer": 5, "partition": 0}},
        "metadata": {"labelspaces": {"_l2p0": [[x["label"], x["name"]] for x in names]}},
    }
    with open(out + "/apartment_v1.1.3.json", "w") as f:
        json.dump(current, f)
        f.write("\n")
    print("kept", len(nodes), "nodes", len(edges), "edges:",
          " ".join(sorted(sym(i) for i in keep)))


if __name__ == "__main__":
    main(*sys.argv[1:4])
