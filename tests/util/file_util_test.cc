// The streamed file digest equals the in-memory one, whatever the file's
// size against the read chunk, and a missing file is an error, not 0.
// VerifyFileDigest tells a missing file from a torn or altered one.
#include "vte/util/file_util.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace vte {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
}

TEST(FileUtilTest, Fnv1a64MatchesTheReferenceValues) {
  // published FNV-1a 64 test vectors
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(Fnv1a64("bar", Fnv1a64("foo")), Fnv1a64("foobar"));
}

TEST(FileUtilTest, FileDigestEqualsTheDigestOfItsBytes) {
  // empty, smaller than a chunk, one chunk exactly, and over a boundary
  for (size_t size :
       {size_t{0}, size_t{5}, size_t{1} << 20, (size_t{3} << 20) + 17}) {
    std::string bytes(size, '\0');
    for (size_t i = 0; i < size; ++i)
      bytes[i] = static_cast<char>((i * 2654435761u) >> 13);
    const std::string path = TempPath("digest");
    ASSERT_TRUE(WriteFileAtomically(path, bytes).ok());
    auto digest = FileFnv1a64(path);
    ASSERT_TRUE(digest.ok()) << digest.status();
    EXPECT_EQ(*digest, Fnv1a64(bytes)) << size;
    std::remove(path.c_str());
  }
}

TEST(FileUtilTest, FileDigestOfAMissingFileIsNotFound) {
  auto digest = FileFnv1a64(TempPath("no_such_file"));
  EXPECT_EQ(digest.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(digest.status().message().find("no_such_file"), std::string::npos);
}

TEST(FileUtilTest, VerifyFileDigestAcceptsOnlyTheSameBytes) {
  const std::string path = TempPath("verify");
  const std::string bytes = "weights of a model";
  ASSERT_TRUE(WriteFileAtomically(path, bytes).ok());
  const int64_t size = static_cast<int64_t>(bytes.size());
  EXPECT_TRUE(VerifyFileDigest(path, size, Fnv1a64(bytes)).ok());
  EXPECT_TRUE(VerifyFileDigest(path, /*size=*/-1, Fnv1a64(bytes)).ok());

  const absl::Status torn = VerifyFileDigest(path, size + 1, Fnv1a64(bytes));
  EXPECT_EQ(torn.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(torn.message().find("size 18 differs from the expected 19"),
            std::string::npos)
      << torn;

  ASSERT_TRUE(WriteFileAtomically(path, "weights of a mode!").ok());
  const absl::Status altered = VerifyFileDigest(path, size, Fnv1a64(bytes));
  EXPECT_EQ(altered.code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(altered.message().find(path + ": digest differs"),
            std::string::npos)
      << altered;
  std::remove(path.c_str());

  for (int64_t s : {size, int64_t{-1}}) {
    const absl::Status missing = VerifyFileDigest(path, s, Fnv1a64(bytes));
    EXPECT_EQ(missing.code(), absl::StatusCode::kNotFound) << missing;
  }
}

}  // namespace
}  // namespace vte
