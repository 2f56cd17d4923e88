// SPDX-License-Identifier: MIT
// The console's command line and its screenshot path, run in-process.
#include <gtest/gtest.h>

#include <QImage>
#include <QTemporaryDir>
#include <fstream>

#include "hapticon/ui/shell/console.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

QStringList args(std::initializer_list<const char*> list) {
  QStringList out{QStringLiteral("hapticon")};
  for (const char* a : list)
    out << QString::fromUtf8(a);
  return out;
}

TEST(ConsoleOptions, Defaults) {
  const ParsedOptions p = parseConsoleOptions(args({}));
  ASSERT_EQ(p.action, ParsedOptions::Action::Run) << p.message.toStdString();
  EXPECT_TRUE(p.options.device.isEmpty());
  EXPECT_TRUE(p.options.screenshot.isEmpty());
  EXPECT_EQ(p.options.after_ms, 300);
  EXPECT_EQ(p.options.size, QSize(1600, 1000));
}

TEST(ConsoleOptions, AllOptions) {
  const ParsedOptions p =
      parseConsoleOptions(args({"--device", "a.json", "--screenshot", "s.png", "--tab", "model",
                                "--after-ms", "50", "--connect", "sim", "--size", "800x600"}));
  ASSERT_EQ(p.action, ParsedOptions::Action::Run) << p.message.toStdString();
  EXPECT_EQ(p.options.device, QStringLiteral("a.json"));
  EXPECT_EQ(p.options.screenshot, QStringLiteral("s.png"));
  EXPECT_EQ(p.options.tab, QStringLiteral("model"));
  EXPECT_EQ(p.options.after_ms, 50);
  EXPECT_EQ(p.options.connect, QStringLiteral("sim"));
  EXPECT_EQ(p.options.size, QSize(800, 600));
}

TEST(ConsoleOptions, BadValuesAreErrorsNamingTheOption) {
  const std::vector<std::pair<QStringList, QString>> cases{
      {args({"--size", "800"}), QStringLiteral("--size")},
      {args({"--size", "10x10"}), QStringLiteral("--size")},
      {args({"--after-ms", "-5"}), QStringLiteral("--after-ms")},
      {args({"--after-ms", "soon"}), QStringLiteral("--after-ms")},
      {args({"--connect", "usb"}), QStringLiteral("--connect")},
      {args({"--bogus"}), QStringLiteral("bogus")},
      {args({"stray"}), QStringLiteral("stray")},
      {args({"--device"}), QStringLiteral("device")},
  };
  for (const auto& [arguments, needle] : cases) {
    const ParsedOptions p = parseConsoleOptions(arguments);
    EXPECT_EQ(p.action, ParsedOptions::Action::Error) << arguments.join(' ').toStdString();
    EXPECT_TRUE(p.message.contains(needle)) << p.message.toStdString();
    EXPECT_FALSE(p.message.contains(QLatin1Char('\n'))) << p.message.toStdString();
  }
  EXPECT_EQ(parseConsoleOptions(args({"--help"})).action, ParsedOptions::Action::Help);
}

TEST(Console, ScreenshotWritesAPngOfTheRequestedSize) {
  QApplication& app = test::qtApp();
  QTemporaryDir dir;
  const QString shot = dir.filePath(QStringLiteral("shot.png"));
  const int status =
      runConsole(app, QStringList{QStringLiteral("hapticon"), QStringLiteral("--screenshot"), shot,
                                  QStringLiteral("--size"), QStringLiteral("1280x800"),
                                  QStringLiteral("--after-ms"), QStringLiteral("20"),
                                  QStringLiteral("--tab"), QStringLiteral("model")});
  EXPECT_EQ(status, 0);
  QImage image;
  ASSERT_TRUE(image.load(shot, "PNG"));
  EXPECT_EQ(image.size(), QSize(1280, 800));
  // Not a blank image: the drawing has many colours.
  int differing = 0;
  const QRgb corner = image.pixel(0, 0);
  for (int y = 0; y < image.height(); y += 7) {
    for (int x = 0; x < image.width(); x += 7)
      differing += image.pixel(x, y) != corner;
  }
  EXPECT_GT(differing, 1000);
}

TEST(Console, BadDeviceOrTabExitsWithStatus2) {
  QApplication& app = test::qtApp();
  QTemporaryDir dir;
  const QString shot = dir.filePath(QStringLiteral("never.png"));
  const QString broken = dir.filePath(QStringLiteral("broken.json"));
  std::ofstream(broken.toStdString()) << "[]";
  EXPECT_EQ(runConsole(app, QStringList{QStringLiteral("hapticon"), QStringLiteral("--device"),
                                        broken, QStringLiteral("--screenshot"), shot}),
            2);
  EXPECT_EQ(
      runConsole(app, QStringList{QStringLiteral("hapticon"), QStringLiteral("--tab"),
                                  QStringLiteral("nope"), QStringLiteral("--screenshot"), shot}),
      2);
  EXPECT_EQ(runConsole(app, QStringList{QStringLiteral("hapticon"), QStringLiteral("--size"),
                                        QStringLiteral("big")}),
            2);
  // The command port of --command is loopback only: a remote address is refused before any
  // socket is opened.
  EXPECT_EQ(runConsole(app, QStringList{QStringLiteral("hapticon"), QStringLiteral("--command"),
                                        QStringLiteral("json:192.168.7.9:9880"),
                                        QStringLiteral("--screenshot"), shot}),
            2);
  EXPECT_FALSE(QFile::exists(shot));
}

TEST(ConsoleOptions, CommandTakesASpec) {
  ParsedOptions p = parseConsoleOptions(args({"--command", "bin:127.0.0.1:9880"}));
  ASSERT_EQ(p.action, ParsedOptions::Action::Run) << p.message.toStdString();
  EXPECT_EQ(p.options.command, QStringLiteral("bin:127.0.0.1:9880"));
  p = parseConsoleOptions(args({"--command", ""}));
  EXPECT_EQ(p.action, ParsedOptions::Action::Error);
  EXPECT_TRUE(p.message.contains(QStringLiteral("--command"))) << p.message.toStdString();
}

TEST(ConsoleOptions, DdsIsAFlag) {
  EXPECT_FALSE(parseConsoleOptions(args({})).options.dds);
  const ParsedOptions p = parseConsoleOptions(args({"--dds"}));
  ASSERT_EQ(p.action, ParsedOptions::Action::Run) << p.message.toStdString();
  EXPECT_TRUE(p.options.dds);
  EXPECT_TRUE(parseConsoleOptions(args({"--help"})).message.contains(QStringLiteral("--dds")));
}

}  // namespace
}  // namespace hapticon::ui
