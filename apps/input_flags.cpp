#include "input_flags.hpp"

namespace aquaev::app {

void add_input_flags(CLI::App& cmd, InputFlags& f) {
  f.o_format = cmd.add_option("--format", f.format, "Input format (default: input.format, auto)")
                   ->check(CLI::IsMember(io::input_formats()));
  f.o_left = cmd.add_option("--left-topic", f.left_topic,
                            "Left event topic (bag), dataset or stream (AEDAT4: name or id); "
                            "overrides input.left_topic");
  f.o_right = cmd.add_option("--right-topic", f.right_topic,
                             "Right event topic; \"\" for a monocular input; overrides "
                             "input.right_topic");
  f.o_imu = cmd.add_option("--imu-topic", f.imu_topic,
                           "IMU topic or stream; \"\" for none; overrides input.imu_topic");
  f.o_right_input = cmd.add_option("--input-right", f.right_input,
                                   "RAW / AEDAT4: a second file holding the right camera "
                                   "(input.right_file)");
  f.o_offset = cmd.add_option("--right-offset-ns", f.right_offset_ns,
                              "Added to the right file's times [ns] (input.right_time_offset_ns)");
  f.o_imu_csv = cmd.add_option("--imu-csv", f.imu_csv,
                               "RAW / AEDAT4: IMU from a CSV file t_ns,ax,ay,az,gx,gy,gz "
                               "(input.imu_file)")
                    ->check(CLI::ExistingFile);
}

void apply_input_flags(const InputFlags& f, io::SourceOptions& o) {
  auto given = [](const CLI::Option* opt) { return opt != nullptr && opt->count() > 0; };
  if (given(f.o_format)) o.format = f.format;
  if (given(f.o_left)) o.left_topic = f.left_topic;
  if (given(f.o_right)) o.right_topic = f.right_topic;
  if (given(f.o_imu)) o.imu_topic = f.imu_topic;
  if (given(f.o_right_input)) o.right_file = f.right_input;
  if (given(f.o_offset)) o.right_time_offset_ns = f.right_offset_ns;
  if (given(f.o_imu_csv)) o.imu_file = f.imu_csv;
}

}  // namespace aquaev::app
