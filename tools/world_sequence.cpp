// world_sequence: renders a stereo sequence of a rover driving a loop over a synthetic terrain,
// with mast pans, to a folder in the EuRoC ASL layout and optionally to a rosbag.
#include <cstdio>

#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_msgs/TFMessage.h>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/common/frames.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/sequence.h"

namespace pp = planetary_perception;
namespace glue = planetary_perception::glue;

namespace {

ros::Time toRos(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

// Writes the frames as a bag: rectified images and camera_info of both cameras, the mast's pan and
// tilt on /tf, its fixed camera mounts on /tf_static (latched), and the ground truth on
// /tf (map -> base_link_ground_truth) and /ground_truth/{base,camera}_pose.
class BagSink {
 public:
  BagSink(const std::string& path, const pp::StereoCamera& rig) : rig_(rig) {
    bag_.open(path, rosbag::bagmode::Write);
    bag_.setCompression(rosbag::compression::LZ4);
    auto [left, right] = pp::world::stereoCameraInfo(rig, "fetch_camera");
    info_[0] = left;
    info_[1] = right;
  }

  void write(const pp::world::SequenceFrame& f, const pp::world::Renderer::StereoPair& pair, bool first) {
    const ros::Time t = toRos(f.stamp_ns);
    namespace fr = pp::frames;
    if (first) {
      tf2_msgs::TFMessage statics;
      const pp::Pose T_left_right = pp::makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(rig_.baseline(), 0, 0));
      statics.transforms.push_back(
          glue::toTransformStamped(f.T_mast_left, "mast_link", fr::kFetchCameraLeftOptical, t));
      statics.transforms.push_back(
          glue::toTransformStamped(f.T_mast_left * T_left_right, "mast_link", fr::kFetchCameraRightOptical, t));
      // A connection header given to rosbag replaces the default one: it must name the type too.
      auto header = boost::make_shared<std::map<std::string, std::string>>();
      (*header)["type"] = ros::message_traits::datatype<tf2_msgs::TFMessage>();
      (*header)["md5sum"] = ros::message_traits::md5sum<tf2_msgs::TFMessage>();
      (*header)["message_definition"] = ros::message_traits::definition<tf2_msgs::TFMessage>();
      (*header)["latching"] = "1";
      (*header)["callerid"] = "/world_sequence";
      bag_.write("/tf_static", t, statics, header);
    }
    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(glue::toTransformStamped(f.T_base_mast, fr::kBaseLink, "mast_link", t));
    tf.transforms.push_back(glue::toTransformStamped(f.T_map_base, fr::kMap, "base_link_ground_truth", t));
    bag_.write("/tf", t, tf);
    const char* sides[2] = {"left", "right"};
    const char* frames[2] = {fr::kFetchCameraLeftOptical, fr::kFetchCameraRightOptical};
    for (int c = 0; c < 2; ++c) {
      std_msgs::Header h;
      h.stamp = t;
      h.frame_id = frames[c];
      h.seq = seq_;
      const cv::Mat& image = c == 0 ? pair.left.image : pair.right.image;
      const std::string enc =
          image.channels() == 3 ? sensor_msgs::image_encodings::BGR8 : sensor_msgs::image_encodings::MONO8;
      const std::string ns = std::string("/fetch_camera/") + sides[c];
      bag_.write(ns + "/image_rect", t, glue::toImageMsg(image, enc, h));
      bag_.write(ns + "/camera_info", t, glue::toCameraInfoMsg(info_[c], h));
    }
    geometry_msgs::PoseStamped base, cam;
    base.header.stamp = cam.header.stamp = t;
    base.header.frame_id = cam.header.frame_id = fr::kMap;
    base.pose = glue::toPoseMsg(f.T_map_base);
    cam.pose = glue::toPoseMsg(f.T_map_left());
    bag_.write("/ground_truth/base_pose", t, base);
    bag_.write("/ground_truth/camera_pose", t, cam);
    ++seq_;
  }

  void close() { bag_.close(); }

 private:
  rosbag::Bag bag_;
  pp::StereoCamera rig_;
  pp::CameraInfo info_[2];
  std::uint32_t seq_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  pp::world::SequenceConfig cfg;
  std::string out, bag_path, scene_file;
  int seed = 1, jobs = 2;
  bool quiet = false;
  pp::CommandLine cli("world_sequence",
                      "Renders a synthetic stereo sequence: a rover drives a closed loop over a terrain with rocks,\n"
                      "craters and mounds (40 m x 50 m by default), panning its mast every few metres. Writes the\n"
                      "EuRoC ASL layout (mav0/cam0, mav0/cam1, ground truth) and, with --bag, a rosbag.");
  cli.option("out", out, "output folder (EuRoC ASL layout)", true);
  cli.option("bag", bag_path, "also write this rosbag");
  cli.option("scene", scene_file, "scene YAML (SceneConfig keys); default: the 40 m x 50 m site");
  cli.option("seed", seed, "scene seed when no --scene is given, and sensor-noise seed");
  cli.option("rig", cfg.rig, "stereo rig: construction, grasshopper, flea");
  cli.option("scale", cfg.scale, "resolution scale");
  cli.option("rate", cfg.rate_hz, "frame rate [Hz]");
  cli.option("speed", cfg.speed_m_s, "rover speed [m/s]");
  cli.option("radius-x", cfg.loop_radius_x_m, "loop semi-axis along east [m]");
  cli.option("radius-y", cfg.loop_radius_y_m, "loop semi-axis along north [m]");
  cli.option("pan-every", cfg.pan_every_m, "pan the mast every this many metres (0: never)");
  cli.option("pan-amplitude", cfg.pan_amplitude_deg, "mast pan amplitude [deg]");
  cli.option("mast-height", cfg.mast_height_m, "camera height on the mast [m] (hazard cameras: about 0.7)");
  cli.option("tilt", cfg.tilt_deg, "camera tilt, down [deg]");
  cli.option("frames", cfg.max_frames, "stop after this many frames (0: the whole loop)");
  cli.option("jobs", jobs, "parallel renderers");
  cli.flag("quiet", quiet, "no progress bar");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (seed < 0 || jobs < 1) {
    std::fprintf(stderr, "world_sequence: --seed must be >= 0 and --jobs >= 1\n");
    return 2;
  }
  cfg.seed = static_cast<std::uint64_t>(seed);

  pp::world::SceneConfig scene_cfg = pp::world::SceneConfig::site(cfg.seed);
  if (!scene_file.empty()) {
    try {
      scene_cfg = pp::world::SceneConfig::fromFile(scene_file);
    } catch (const pp::ConfigError& e) {
      std::fprintf(stderr, "world_sequence: %s\n", e.what());
      return 2;
    }
  }
  if (const std::string p = cfg.problem(); !p.empty()) return cli.fail(p, 2);
  const pp::world::Scene scene = pp::world::generateScene(scene_cfg);
  const auto frames = pp::world::planSequence(scene, cfg);
  if (!frames) return cli.fail(frames.error(), 2);
  const pp::StereoCamera rig = pp::world::makeStereo(*pp::world::rigSpec(cfg.rig), cfg.scale);
  auto euroc = pp::world::EurocWriter::create(out, rig, cfg, frames->front().T_mast_left);
  if (!euroc) return cli.fail(euroc.error(), 1);
  pp::world::EurocWriter& writer = euroc.value();
  std::unique_ptr<BagSink> bag;
  try {
    if (!bag_path.empty()) bag = std::make_unique<BagSink>(bag_path, rig);
  } catch (const rosbag::BagException& e) {
    std::fprintf(stderr, "world_sequence: %s: %s\n", bag_path.c_str(), e.what());
    return 1;
  }
  std::fprintf(stderr, "world_sequence: %zu stereo frames (%s, %dx%d) into %s%s\n", frames->size(), cfg.rig.c_str(),
               rig.left().width(), rig.left().height(), out.c_str(), bag ? (" and " + bag_path).c_str() : "");
  pp::world::Renderer renderer(scene);
  const pp::Status status = pp::world::renderSequence(
      renderer, rig, cfg, *frames, jobs,
      [&](std::size_t i, const pp::world::SequenceFrame& f, const pp::world::Renderer::StereoPair& pair) {
        if (bag) {
          try {
            bag->write(f, pair, i == 0);
          } catch (const rosbag::BagException& e) {
            return pp::Status::failure(bag_path + ": " + e.what());
          }
        }
        return writer.write(f, pair);
      },
      !quiet);
  pp::Status closed = status ? writer.close() : status;
  if (bag) bag->close();
  if (!closed) return cli.fail(closed.error(), 1);
  std::printf("wrote %zu stereo frames to %s%s\n", frames->size(), out.c_str(),
              bag ? (" and " + bag_path).c_str() : "");
  return 0;
}
