// ModelStore: a reload swaps in only a model that parses and checks completely; sessions hold the
// model they were given.
#include "core/model_store.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "models/default_model.h"

namespace pointcull::service {
namespace {

std::string WithId(const std::string& id) {
  std::string text = DefaultModelText();
  const std::size_t at = text.find("model_id ") + 9;
  return text.substr(0, at) + id + text.substr(text.find('\n', at));
}

class ModelStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() / ("pointcull-model-store-" + std::to_string(getpid()))).string();
    Write(WithId("model-a"));
  }
  void TearDown() override { std::remove(path_.c_str()); }
  void Write(const std::string& text) { std::ofstream(path_, std::ios::binary | std::ios::trunc) << text; }
  // As an operator installs a model: written beside it, then renamed over it.
  void Replace(const std::string& text) {
    const std::string tmp = path_ + ".new";
    std::ofstream(tmp, std::ios::binary) << text;
    std::filesystem::rename(tmp, path_);
  }
  std::string path_;
};

TEST_F(ModelStoreTest, AReloadSwapsTheModelAndWhatWasHandedOutStays) {
  auto store = ModelStore::Open(path_);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  const std::shared_ptr<const SvmClassifier> held = (*store)->Current();
  EXPECT_EQ(held->model_id(), "model-a");
  Write(WithId("model-b"));
  const ModelReload r = (*store)->Reload();
  ASSERT_TRUE(r.ok) << r.error.ToString();
  EXPECT_EQ(r.current->model_id(), "model-b");
  EXPECT_EQ(r.previous->model_id(), "model-a");
  EXPECT_EQ((*store)->Current()->model_id(), "model-b");
  EXPECT_EQ(held->model_id(), "model-a") << "a session's model lives as long as the session";
  EXPECT_EQ(held->labels().size(), 6U);
}

// libsvm would read a file cut inside its support vectors by repeating the last one it read: every
// cut must be refused before libsvm sees it, and the old model keep serving.
TEST_F(ModelStoreTest, EveryCutOfTheFileIsRefusedAndTheOldModelServes) {
  auto store = ModelStore::Open(path_);
  ASSERT_TRUE(store.ok());
  const std::string full = WithId("model-b");
  int refused = 0, tried = 0;
  for (std::size_t cut = 0; cut + 1 < full.size(); cut += 97) {
    ++tried;
    Write(full.substr(0, cut));
    const ModelReload r = (*store)->Reload();
    EXPECT_FALSE(r.ok) << "cut at " << cut << " of " << full.size() << " was taken";
    refused += r.ok ? 0 : 1;
    EXPECT_EQ((*store)->Current()->model_id(), "model-a");
  }
  EXPECT_EQ(refused, tried);
  // The last support vector without its newline (the file cut just before its end) too.
  Write(full.substr(0, full.size() - 1));
  const ModelReload last = (*store)->Reload();
  EXPECT_FALSE(last.ok);
  EXPECT_NE(last.error.message().find("cut short"), std::string::npos) << last.error.message();
}

TEST_F(ModelStoreTest, SupportVectorsThatDoNotFitTheDescriptorAreRefused) {
  auto store = ModelStore::Open(path_);
  ASSERT_TRUE(store.ok());
  std::string text = WithId("model-b");
  const std::size_t sv = text.find("\nSV\n") + 4;
  const std::size_t feature = text.find(" 1:", sv);
  Write(text.substr(0, feature) + " 46:0.5" + text.substr(text.find('\n', feature)));  // past the 45 features
  EXPECT_FALSE((*store)->Reload().ok);
  Write(text + "0 0 0 0 0 1:0.5\n");  // one vector more than total_sv
  EXPECT_FALSE((*store)->Reload().ok);
  EXPECT_EQ((*store)->Current()->model_id(), "model-a");
}

// The watch asks the store, which noted the file's version as it read it: a file replaced after the
// server read it, before anything looked, is a change (a watch that took its first look itself
// missed a model installed while the server started).
TEST_F(ModelStoreTest, AFileReplacedAfterItWasReadIsAChangeUntilItIsReadAgain) {
  auto store = ModelStore::Open(path_);
  ASSERT_TRUE(store.ok());
  Replace(WithId("model-b"));
  EXPECT_TRUE((*store)->FileChangedSinceRead()) << "replaced before anything looked";
  EXPECT_TRUE((*store)->FileChangedSinceRead()) << "asking does not read";
  ASSERT_TRUE((*store)->Reload().ok);
  EXPECT_FALSE((*store)->FileChangedSinceRead());
  EXPECT_EQ((*store)->Current()->model_id(), "model-b");
  Write(WithId("model-c"));  // rewritten in place: same inode, new modification time
  EXPECT_TRUE((*store)->FileChangedSinceRead());
}

TEST_F(ModelStoreTest, ABadVersionIsReadOnceAndAMissingFileIsNoChange) {
  auto store = ModelStore::Open(path_);
  ASSERT_TRUE(store.ok());
  EXPECT_FALSE((*store)->FileChangedSinceRead()) << "the file as it was read";
  Replace("pointcull-model 1\nmodel_id broken\n");
  ASSERT_TRUE((*store)->FileChangedSinceRead());
  EXPECT_FALSE((*store)->Reload().ok);
  EXPECT_FALSE((*store)->FileChangedSinceRead()) << "a bad version is not worth reading again";
  std::remove(path_.c_str());
  EXPECT_FALSE((*store)->FileChangedSinceRead()) << "a missing file (mid-rename) is no model";
  Replace(WithId("model-b"));
  ASSERT_TRUE((*store)->FileChangedSinceRead());
  ASSERT_TRUE((*store)->Reload().ok);
  EXPECT_EQ((*store)->Current()->model_id(), "model-b");
}

TEST(ModelStoreBuiltInTest, TheBuiltInModelHasNoFileToReload) {
  auto store = ModelStore::Open("");
  ASSERT_TRUE(store.ok());
  EXPECT_EQ((*store)->source(), kBuiltInModelSource);
  const ModelReload r = (*store)->Reload();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.message().find("built-in"), std::string::npos);
  EXPECT_EQ(r.current->model_id(), "default-sim6");
  EXPECT_FALSE((*store)->FileChangedSinceRead());
}

}  // namespace
}  // namespace pointcull::service
