#include "Tracking/serve_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace nir {
namespace {

TEST(ServeConfig, DefaultsAreTheREADMECommand) {
  const ServeConfig c = ServeConfigFromJson(nlohmann::json::object());
  EXPECT_EQ(c.source_name(), "simulate");
  EXPECT_EQ(c.host, "127.0.0.1");
  EXPECT_EQ(c.port, 18944);
  EXPECT_EQ(c.rate, 60.0);
  EXPECT_FALSE(c.send_invalid);  // PlusServer's default: valid transforms only
  EXPECT_EQ(c.max_clients, 32u);
  EXPECT_EQ(c.recordings, "");   // recording off unless a folder is given
}

TEST(ServeConfig, RoundTripsEveryKey) {
  ServeConfig c;
  c.input = "/data/seq";
  c.tools = {"a.json", "dir"};
  c.reference = "ToolC";
  c.port = 0;
  c.rate = 210;
  c.exit_at_end = true;
  c.wait_clients = 3;
  c.client_queue = 4;
  c.max_tip_error = 0.8;
  c.marker_allowance = 0.1;
  c.send_invalid = true;
  c.max_clients = 3;
  c.recordings = "/data/recordings";
  c.preload = true;
  c.pixel_format = "Mono12";
  c.exposure = 1500;
  c.gain = 2.5;
  c.trigger = "hardware";
  c.trigger_source = "Line1";
  c.give_up_after = 30;
  const nlohmann::json j = ServeConfigToJson(c);
  const ServeConfig back = ServeConfigFromJson(j);
  EXPECT_EQ(ServeConfigToJson(back), j);
  EXPECT_EQ(back.source_name(), "input");
  EXPECT_TRUE(back.send_invalid);
  EXPECT_EQ(back.max_clients, 3u);
  EXPECT_EQ(back.recordings, "/data/recordings");
  EXPECT_TRUE(back.preload);
}

TEST(ServeConfig, ErrorsNameTheKeyAndFile) {
  auto message = [](const nlohmann::json& j) {
    try {
      ServeConfigFromJson(j, "serve.json");
    } catch (const ServeConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{"prot", 1}}).find("serve.json: key \"prot\""), std::string::npos);
  EXPECT_NE(message({{"port", "x"}}).find("key \"port\" has the wrong type"), std::string::npos);
  EXPECT_NE(message({{"rate", 500}}).find("\"rate\""), std::string::npos);
  EXPECT_NE(message({{"port", 70000}}).find("\"port\""), std::string::npos);
  EXPECT_NE(message({{"max_tip_error", -1}}).find("\"max_tip_error\""), std::string::npos);
  EXPECT_NE(message({{"marker_allowance", -0.1}}).find("\"marker_allowance\""), std::string::npos);
  EXPECT_NE(message({{"max_clients", 0}}).find("\"max_clients\""), std::string::npos);
  EXPECT_NE(message({{"send_invalid", "yes"}}).find("\"send_invalid\" has the wrong type"), std::string::npos);
  EXPECT_NE(message({{"input", "s"}, {"simulate", true}}).find("at most one source"), std::string::npos);
  EXPECT_NE(message({{"cameras", "onlyone"}}).find("LEFT_ID,RIGHT_ID"), std::string::npos);
  EXPECT_NE(message({{"trigger", "sometimes"}}).find("\"trigger\""), std::string::npos);
  EXPECT_NE(message({{"exposure", -10}}).find("\"exposure\""), std::string::npos);
  EXPECT_NE(message({{"gain", -3}}).find("\"gain\""), std::string::npos);
  EXPECT_NE(message({{"give_up_after", -1}}).find("\"give_up_after\""), std::string::npos);
  EXPECT_NE(message({{"trigger", "hardware"}, {"trigger_source", ""}}).find("\"trigger_source\""), std::string::npos);
  // Cameras keep their own rate unless one is given.
  EXPECT_FALSE(ServeConfigFromJson({{"cameras", "L1,R2"}}).rate_given);
  EXPECT_TRUE(ServeConfigFromJson({{"cameras", "L1,R2"}, {"rate", 30}}).rate_given);
  const ServeConfig cams = ServeConfigFromJson({{"cameras", "L1,R2"}});
  EXPECT_EQ(cams.cameras, (std::vector<std::string>{"L1", "R2"}));
}

TEST(ServeConfig, AnIntegerOptionOutsideItsTypeIsAConfigErrorNotACast) {
  // A literal too long for 64 bits is read as a double; casting it to int is undefined.
  const nlohmann::json huge = nlohmann::json::parse(R"({"port": 2222222222222222222222222222220})");
  EXPECT_THROW(ServeConfigFromJson(huge), ServeConfigError);
  for (const char* text : {R"({"port": 1e10})", R"({"port": 18944.5})", R"({"max_clients": -1})", R"({"full_search_every": 4294967296})",
                           R"({"client_queue": 18446744073709551616})", R"({"port": true})"}) {
    EXPECT_THROW(ServeConfigFromJson(nlohmann::json::parse(text)), ServeConfigError) << text;
  }
  try {
    ServeConfigFromJson(nlohmann::json::parse(R"({"port": 1e10})"), "serve.json");
  } catch (const ServeConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("serve.json: key \"port\" must be an integer"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ServeConfigFromJson(nlohmann::json::parse(R"({"port": 19000})")).port, 19000);
}

TEST(ServeConfig, ANumberBeyondDoubleRangeIsAConfigError) {
  const std::string path = std::string(NIR_TEST_TMP_DIR) + "/serve_config_overflow.json";
  std::filesystem::create_directories(NIR_TEST_TMP_DIR);
  std::ofstream(path) << "{\"rate\": -1e999}";  // nlohmann's out_of_range, not a parse_error
  EXPECT_THROW(LoadServeConfig(path), ServeConfigError);
}

TEST(ServeConfig, LoadsAFileAndReportsBadJson) {
  const std::string path = std::string(NIR_TEST_TMP_DIR) + "/serve_config_test.json";
  std::filesystem::create_directories(NIR_TEST_TMP_DIR);
  {
    std::ofstream(path) << R"({"port": 19000, "rate": 30})";
  }
  EXPECT_EQ(LoadServeConfig(path).port, 19000);
  {
    std::ofstream(path) << "{\"port\": ";
  }
  EXPECT_THROW(LoadServeConfig(path), ServeConfigError);
  EXPECT_THROW(LoadServeConfig(path + ".missing"), ServeConfigError);
}

}  // namespace
}  // namespace nir
