#include "presight/util/file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>

#include "presight/testing/testing.h"

namespace presight {
namespace {

TEST(FileTest, WritesAtomicallyAndReadsBack) {
  const std::filesystem::path dir = testing::TempDir();
  const std::string path = (dir / "file_test.txt").string();
  ASSERT_TRUE(WriteFileAtomically(path, "first\n").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "second\n").ok());
  auto text = ReadFileText(path);
  ASSERT_TRUE(text.ok()) << text.error().message();
  EXPECT_EQ(*text, "second\n");
  // No temporary file is left beside it.
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    entries += entry.path().filename().string().rfind("file_test.txt", 0) == 0;
  }
  EXPECT_EQ(entries, 1);
}

TEST(FileTest, KeepsTheModeOfAReplacedFile) {
  const std::string path = (std::filesystem::path(testing::TempDir()) / "mode_test.sh").string();
  ASSERT_TRUE(WriteFileAtomically(path, "#!/bin/sh\n").ok());
  ASSERT_EQ(::chmod(path.c_str(), 0750), 0);
  ASSERT_TRUE(WriteFileAtomically(path, "#!/bin/sh\necho\n").ok());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0750u);
}

TEST(FileTest, ErrorsNameThePath) {
  auto missing = ReadFileText("/nonexistent/presight/file.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message().find("/nonexistent/presight/file.txt"), std::string::npos);
  const Status unwritable = WriteFileAtomically("/nonexistent/presight/out.txt", "x");
  ASSERT_FALSE(unwritable.ok());
  EXPECT_EQ(unwritable.error().code(), ErrorCode::kIo);
  EXPECT_NE(unwritable.error().message().find("/nonexistent/presight/out.txt"), std::string::npos);
}

}  // namespace
}  // namespace presight
