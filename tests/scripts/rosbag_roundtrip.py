#!/usr/bin/python3
"""Cross-checks AquaEV's bag writer against python3-rosbag (Debian).

usage: rosbag_roundtrip.py SPEC OURS.bag THEIRS.bag DUMP
       rosbag_roundtrip.py --write SPEC OUT.bag COMPRESSION CHUNK_THRESHOLD

SPEC (written by tests/unit/io/test_bag_writer.cpp) lists messages, one per line:
  E topic stamp_ns width height n     then n lines "t_ns x y polarity"
  I topic t_ns ax ay az gx gy gz
  P topic t_ns px py pz qx qy qz qw frame_id
The script (1) reads OURS.bag with python3-rosbag, deserialising every message with classes that
genpy generates from the bag's own connection headers, and writes what it read to DUMP in the SPEC
format; (2) writes THEIRS.bag from SPEC with python3-rosbag and genpy classes generated from the
standard message definitions below, so the C++ test can read both bags back and compare.
With --write it only writes SPEC to OUT.bag, with COMPRESSION none | bz2 | lz4 and chunks of
CHUNK_THRESHOLD bytes (messages in SPEC order: topic after topic, so chunks overlap in time).
Exit code 3 means python3-rosbag/genpy are unavailable (the test skips).
"""
import sys

try:
    import genpy
    import genpy.dynamic
    import rosbag
except ImportError as e:  # pragma: no cover
    print("python3-rosbag unavailable: %s" % e)
    sys.exit(3)

SEP = "\n" + "=" * 80 + "\n"
HEADER = "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
QUAT = "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
VEC3 = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
POINT = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
DEFS = {
    "dvs_msgs/EventArray": "std_msgs/Header header\nuint32 height\nuint32 width\nEvent[] events\n"
    + SEP + HEADER + SEP + "MSG: dvs_msgs/Event\nuint16 x\nuint16 y\ntime ts\nbool polarity\n",
    "sensor_msgs/Imu": "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
    "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
    "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
    "float64[9] linear_acceleration_covariance\n" + SEP + HEADER + SEP + QUAT + SEP + VEC3,
    "geometry_msgs/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose\n" + SEP + HEADER
    + SEP + "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\n"
    "geometry_msgs/Quaternion orientation\n" + SEP + POINT + SEP + QUAT,
}


def classes(name):
    return genpy.dynamic.generate_dynamic(name, DEFS[name])


def t_of(ns):
    return genpy.Time(ns // 1000000000, ns % 1000000000)


def ns_of(t):
    return t.secs * 1000000000 + t.nsecs


def g(v):
    return "%.17g" % v


def read_spec(path):
    msgs = []
    with open(path) as f:
        lines = iter(f.read().splitlines())
        for line in lines:
            p = line.split()
            if not p:
                continue
            if p[0] == "E":
                n = int(p[5])
                ev = [tuple(int(v) for v in next(lines).split()) for _ in range(n)]
                msgs.append(("E", p[1], int(p[2]), int(p[3]), int(p[4]), ev))
            elif p[0] == "I":
                msgs.append(("I", p[1], int(p[2])) + tuple(float(v) for v in p[3:9]))
            elif p[0] == "P":
                msgs.append(("P", p[1], int(p[2])) + tuple(float(v) for v in p[3:10]) + (p[10],))
    return msgs


def dump(bag_path, out_path):
    with rosbag.Bag(bag_path) as bag, open(out_path, "w") as out:
        for topic, m, t in bag.read_messages():
            kind = m._type
            if kind == "dvs_msgs/EventArray":
                out.write("E %s %d %d %d %d\n" % (topic, ns_of(m.header.stamp), m.width, m.height,
                                                  len(m.events)))
                for e in m.events:
                    out.write("%d %d %d %d\n" % (ns_of(e.ts), e.x, e.y, 1 if e.polarity else 0))
            elif kind == "sensor_msgs/Imu":
                a, w = m.linear_acceleration, m.angular_velocity
                out.write("I %s %d %s\n" % (topic, ns_of(m.header.stamp),
                                            " ".join(g(v) for v in (a.x, a.y, a.z, w.x, w.y, w.z))))
            elif kind == "geometry_msgs/PoseStamped":
                p, q = m.pose.position, m.pose.orientation
                out.write("P %s %d %s %s\n" % (topic, ns_of(m.header.stamp), " ".join(
                    g(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w)), m.header.frame_id))
            else:
                raise SystemExit("unexpected type %s" % kind)
            if ns_of(t) != (ns_of(m.header.stamp)):
                raise SystemExit("message time differs from header stamp on %s" % topic)


def write(spec, bag_path, compression="none", chunk_threshold=768 * 1024):
    ev_cls = classes("dvs_msgs/EventArray")
    imu_cls = classes("sensor_msgs/Imu")["sensor_msgs/Imu"]
    pose_cls = classes("geometry_msgs/PoseStamped")["geometry_msgs/PoseStamped"]
    arr_cls, e_cls = ev_cls["dvs_msgs/EventArray"], ev_cls["dvs_msgs/Event"]
    with rosbag.Bag(bag_path, "w", compression=compression, chunk_threshold=chunk_threshold) as bag:
        for m in spec:
            if m[0] == "E":
                _, topic, stamp, w, h, ev = m
                msg = arr_cls()
                msg.header.stamp = t_of(stamp)
                msg.width, msg.height = w, h
                msg.events = [e_cls(x=x, y=y, ts=t_of(t), polarity=bool(p)) for t, x, y, p in ev]
                bag.write(topic, msg, t_of(stamp))
            elif m[0] == "I":
                _, topic, stamp, ax, ay, az, gx, gy, gz = m
                msg = imu_cls()
                msg.header.stamp = t_of(stamp)
                msg.orientation.w = 1.0
                msg.orientation_covariance[0] = -1.0
                msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = ax, ay, az
                msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = gx, gy, gz
                bag.write(topic, msg, t_of(stamp))
            else:
                _, topic, stamp, px, py, pz, qx, qy, qz, qw, frame = m
                msg = pose_cls()
                msg.header.stamp = t_of(stamp)
                msg.header.frame_id = frame
                msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = px, py, pz
                o = msg.pose.orientation
                o.x, o.y, o.z, o.w = qx, qy, qz, qw
                bag.write(topic, msg, t_of(stamp))


def main():
    if sys.argv[1] == "--write":
        spec_path, out, compression, threshold = sys.argv[2:6]
        write(read_spec(spec_path), out, compression, int(threshold))
        return
    spec_path, ours, theirs, dump_path = sys.argv[1:5]
    dump(ours, dump_path)
    write(read_spec(spec_path), theirs)
    # The md5 sums python computes from the definitions must be the ones our writer stamps.
    for name in DEFS:
        print("%s %s" % (name, classes(name)[name]._md5sum))


if __name__ == "__main__":
    main()
