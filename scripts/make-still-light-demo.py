#!/usr/bin/env python3
"""Writes a copy of the demo scene whose extra animation "camera_arc_still_light" moves the camera
along "camera_arc" and also keys the light 'swing' at its rest position. An animation that moves
a light is not a viewpoint dimension, so a space along it solves every sample's diffuse layer on
its own: the "per sample" side of docs/benchmarks.md, "Diffuse groups across a camera animation".

    python3 scripts/make-still-light-demo.py assets/demo/demo.glb OUT.glb
"""
import json
import struct
import sys


def main(source, target):
    data = open(source, "rb").read()
    magic, version, _ = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2:
        sys.exit(f"make-still-light-demo: {source} is not a glTF 2 binary")
    json_length, _ = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20:20 + json_length])
    bin_offset = 20 + json_length
    bin_length, _ = struct.unpack_from("<II", data, bin_offset)
    binary = bytearray(data[bin_offset + 8:bin_offset + 8 + bin_length])

    arc = next((a for a in gltf.get("animations", []) if a["name"] == "camera_arc"), None)
    light = next((i for i, n in enumerate(gltf["nodes"]) if n.get("name") == "swing"), None)
    if arc is None or light is None:
        sys.exit(f"make-still-light-demo: {source} has no animation 'camera_arc' or no node 'swing'")
    times = arc["samplers"][0]["input"]
    keys = gltf["accessors"][times]["count"]
    rest = gltf["nodes"][light].get("translation", [0.0, 0.0, 0.0])

    # The light's rest position at every key, appended to the binary chunk.
    while len(binary) % 4:
        binary.append(0)
    offset = len(binary)
    binary += struct.pack(f"<{3 * keys}f", *(rest * keys))
    gltf["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": 12 * keys})
    gltf["accessors"].append({"bufferView": len(gltf["bufferViews"]) - 1, "componentType": 5126, "count": keys,
                              "type": "VEC3", "min": rest, "max": rest})
    gltf["buffers"][0]["byteLength"] = len(binary)

    samplers = [dict(s) for s in arc["samplers"]]
    samplers.append({"input": times, "output": len(gltf["accessors"]) - 1, "interpolation": "LINEAR"})
    channels = [dict(c) for c in arc["channels"]]
    channels.append({"sampler": len(samplers) - 1, "target": {"node": light, "path": "translation"}})
    gltf["animations"].append({"name": "camera_arc_still_light", "samplers": samplers, "channels": channels})

    text = json.dumps(gltf, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    while len(binary) % 4:
        binary.append(0)
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(binary))
    out += struct.pack("<II", len(text), 0x4E4F534A) + text
    out += struct.pack("<II", len(binary), 0x004E4942) + bytes(binary)
    with open(target, "wb") as f:
        f.write(out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: python3 scripts/make-still-light-demo.py DEMO.glb OUT.glb")
    main(sys.argv[1], sys.argv[2])
