// The job store's PostgreSQL connections are bounded (server/store/
// pg_connection.cc): a statement gives up after 30 s unless the URL says
// otherwise, so a silent database fails calls instead of hanging them.
#include "server/store/pg_connection.h"

#include <gtest/gtest.h>

#include "tests/service/postgres_server.h"

namespace mg::testing {
namespace {

using server::PgConnection;

std::string Show(PgConnection* db, const std::string& setting) {
  auto rows = db->Exec("SHOW " + setting);
  EXPECT_TRUE(rows.ok()) << rows.status().message();
  return rows.ok() && rows->size() == 1 ? rows->Text(0, 0) : "";
}

TEST(PgConnectionBounds, StatementsTimeOutByDefaultAndTheUrlWins) {
  std::unique_ptr<PostgresServer> pg;
  MG_REQUIRE_POSTGRES(pg);
  const std::string url = pg->NewDatabase();
  auto plain = PgConnection::Open(url);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_EQ(Show(plain->get(), "statement_timeout"), "30s");

  const char* sep = url.find('?') == std::string::npos ? "?" : "&";
  auto own =
      PgConnection::Open(url + sep + "options=-c%20statement_timeout%3D1500");
  ASSERT_TRUE(own.ok()) << own.status().message();
  EXPECT_EQ(Show(own->get(), "statement_timeout"), "1500ms");
  // ... and is enforced: a longer statement fails, the connection lives on.
  EXPECT_FALSE((*own)->Exec("SELECT pg_sleep(3)").ok());
  EXPECT_EQ(Show(own->get(), "statement_timeout"), "1500ms");
}

}  // namespace
}  // namespace mg::testing
