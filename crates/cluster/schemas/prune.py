# Keeps the definitions of _definitions.json that the kinds below reach
# through $ref, each verbatim (see README.md). Usage: prune.py SRC DST
import json, sys
src, dst = sys.argv[1], sys.argv[2]
kinds = ["job-batch-v1.json", "configmap-v1.json"]
defs = json.load(open(f"{src}/_definitions.json"))
raw = open(f"{src}/_definitions.json").read()
assert json.dumps(defs, indent=2, ensure_ascii=True) == raw, "round trip"
prefix = "/api/_definitions.json#/$defs/"
def refs(node):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "$ref":
                yield v
            else:
                yield from refs(v)
    elif isinstance(node, list):
        for v in node:
            yield from refs(v)
todo = [r for k in kinds for r in refs(json.load(open(f"{src}/{k}")))]
keep = set()
while todo:
    r = todo.pop()
    local = "#/$defs/"
    assert r.startswith(prefix) or r.startswith(local), r
    name = r.split("/$defs/", 1)[1]
    if name not in keep:
        keep.add(name)
        todo.extend(refs(defs["$defs"][name]))
out = dict(defs)
out["$defs"] = {k: v for k, v in defs["$defs"].items() if k in keep}
with open(f"{dst}/_definitions.json", "w") as f:
    f.write(json.dumps(out, indent=2, ensure_ascii=True))
print(len(keep), "of", len(defs["$defs"]), "definitions kept")
