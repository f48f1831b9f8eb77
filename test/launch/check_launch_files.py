#!/usr/bin/env python3
"""Parses every launch file of the package as roslaunch would (arguments, includes, conditions,
substitutions) and checks what users rely on: every node's executable exists; pipeline.launch
places nodes on the machines its arguments name, with the env-loader; replay.launch plays with
--clock under use_sim_time; record.launch records the inputs and outputs. Prints each problem and
exits 1 on any. Usage: check_launch_files.py <package folder>"""
import glob
import os
import sys

import roslaunch.config
import roslaunch.xmlloader
import roslib.packages

problems = []


def load(path, *args):
    config = roslaunch.config.ROSLaunchConfig()
    try:
        roslaunch.xmlloader.XmlLoader().load(path, config, argv=['check'] + list(args), verbose=False)
    except Exception as e:  # roslaunch raises several kinds; each is a problem of the file
        problems.append('%s %s: %s' % (os.path.basename(path), ' '.join(args), e))
        return None
    return config


def nodes(config):
    return {n.namespace + n.name: n for n in config.nodes} if config else {}


def expect(condition, message):
    if not condition:
        problems.append(message)


def main(root):
    launch = os.path.join(root, 'launch')
    required = {'replay.launch': ['bag:=/tmp/drive.bag']}
    for path in sorted(glob.glob(os.path.join(launch, '*.launch'))):
        name = os.path.basename(path)
        for extra in ([], ['rviz:=true']):
            config = load(path, *(required.get(name, []) + extra))
            for full, n in nodes(config).items():
                try:
                    found = roslib.packages.find_node(n.package, n.type)
                except Exception as e:
                    found, why = [], str(e)
                else:
                    why = 'not found'
                expect(found, '%s: node %s: executable %s/%s %s' % (name, full, n.package, n.type, why))

    pipeline = os.path.join(launch, 'pipeline.launch')
    local = nodes(load(pipeline))
    expected = ['/rover_frames', '/fetch_camera/left/segmentation/segmentation', '/tube_localization',
                '/skyline_localization', '/mast_camera/segmentation/segmentation', '/toolpoint_servo',
                '/stereo_slam', '/diagnostic_aggregator']
    for n in expected:
        expect(n in local, 'pipeline.launch: no node %s (has %s)' % (n, sorted(local)))
        expect(n not in local or not local[n].machine_name, 'pipeline.launch: %s on a machine by default' % n)
    remote = load(pipeline, 'compute_address:=rover-compute', 'compute_user:=rover',
                  'skyline_machine:=compute', 'slam_machine:=compute')
    if remote:
        machine = remote.machines.get('compute')
        expect(machine is not None, 'pipeline.launch: compute_address set, no machine "compute"')
        if machine:
            expect(machine.address == 'rover-compute' and machine.user == 'rover',
                   'pipeline.launch: machine compute is %s@%s' % (machine.user, machine.address))
            expect(machine.env_loader and machine.env_loader.endswith('scripts/env_loader.sh'),
                   'pipeline.launch: machine compute has env-loader %s' % machine.env_loader)
        placed = {k: n.machine_name for k, n in nodes(remote).items()}
        for n in ['/skyline_localization', '/mast_camera/segmentation/segmentation', '/stereo_slam']:
            expect(placed.get(n) == 'compute', 'pipeline.launch: %s on %s, not compute' % (n, placed.get(n)))
        for n in ['/tube_localization', '/fetch_camera/left/segmentation/segmentation', '/toolpoint_servo']:
            expect(not placed.get(n), 'pipeline.launch: %s on %s, not here' % (n, placed.get(n)))
    expect(os.access(os.path.join(root, 'scripts', 'env_loader.sh'), os.X_OK), 'scripts/env_loader.sh not executable')
    # Without the tube localizer the SLAM owns map -> odom; with it, it is the odometry only.
    for args, frame, map_tf in (([], 'slam_map', False), (['tube:=false'], 'map', True)):
        config = load(pipeline, *args)
        if config:
            params = {k: p.value for k, p in config.params.items()}
            expect(params.get('/stereo_slam/frames/map') == frame and params.get('/stereo_slam/publish_map_tf') == map_tf,
                   'pipeline.launch %s: the SLAM map frame %s, publish_map_tf %s' % (
                       ' '.join(args), params.get('/stereo_slam/frames/map'), params.get('/stereo_slam/publish_map_tf')))

    replay = load(os.path.join(launch, 'replay.launch'), 'bag:=/tmp/drive.bag', 'bag_camera:=stereo', 'loop:=true')
    if replay:
        params = {k: p.value for k, p in replay.params.items()}
        expect(params.get('/use_sim_time') is True, 'replay.launch: use_sim_time not set')
        expect(params.get('/stereo_slam/deterministic') is True, 'replay.launch: the SLAM is not deterministic')
        player = nodes(replay).get('/player')
        expect(player is not None, 'replay.launch: no /player')
        if player:
            args = player.args.split()
            expect('--clock' in args and '--loop' in args and '/tmp/drive.bag' in args,
                   'replay.launch: rosbag play %s' % player.args)
            expect(['/stereo/left/image_rect', '/fetch_camera/left/image_rect'] in player.remap_args,
                   'replay.launch: bag_camera not remapped: %s' % player.remap_args)
        expect('/rover_frames' not in nodes(replay), 'replay.launch: rover_frames runs beside the bag\'s tf')

    record = load(os.path.join(launch, 'record.launch'), 'prefix:=/tmp/run', 'extra_topics:=/extra')
    if record:
        recorder = nodes(record).get('/recorder')
        topics = recorder.args.split() if recorder else []
        for t in ['/tf', '/tf_static', '/fetch_camera/left/image_rect', '/fetch_camera/right/camera_info',
                  '/tube_localization/result', '/skyline_localization/fix', '/toolpoint_servo/error',
                  '/stereo_slam/odometry', '/diagnostics_agg', '/extra']:
            expect(t in topics, 'record.launch: does not record %s' % t)
        expect('/tmp/run' in topics, 'record.launch: prefix not passed to rosbag record')

    for p in problems:
        print(p)
    print('%d launch files checked, %d problems' % (len(glob.glob(os.path.join(launch, '*.launch'))), len(problems)))
    return 1 if problems else 0


if __name__ == '__main__':
    if len(sys.argv) != 2 or sys.argv[1] in ('-h', '--help'):
        print(__doc__)
        sys.exit(0 if len(sys.argv) == 2 else 2)
    sys.exit(main(sys.argv[1]))
